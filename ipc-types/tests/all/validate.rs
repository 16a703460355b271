//! Every consumer's first line of defence: bad samples are rejected with a reason.

use proptest::prelude::*;
use tandem_ipc::validate::SequenceGuard;
use tandem_ipc::*;

fn valid_state(n: u32) -> JointState {
    let mut s = JointState::zeroed();
    s.header = Header::valid(1, 10, 1);
    s.count = n;
    s
}

#[test]
fn rejects_flags_counts_and_non_finite() {
    let l = Limits::physical(3);
    let mut s = valid_state(3);
    assert!(s.validate(&l).is_ok());
    s.header.flags |= flags::CORRUPT;
    assert_eq!(s.validate(&l), Err(Reject::NotValid));
    let mut s = valid_state(4);
    assert!(matches!(s.validate(&l), Err(Reject::BadCount { .. })));
    s.count = 99;
    assert!(matches!(
        s.validate(&Limits::physical(99)),
        Err(Reject::BadCount { .. })
    ));
    let mut s = valid_state(3);
    s.qd[2] = f64::INFINITY;
    assert_eq!(
        s.validate(&l),
        Err(Reject::NonFinite {
            field: "qd",
            index: 2
        })
    );
    let mut s = valid_state(3);
    s.q[1] = 1e9;
    assert_eq!(
        s.validate(&l),
        Err(Reject::OutOfRange {
            field: "q",
            index: 1
        })
    );
    // values beyond count are not looked at
    let mut s = valid_state(3);
    s.q[5] = f64::NAN;
    assert!(s.validate(&l).is_ok());
}

#[test]
fn sequence_guard_rejects_duplicates_and_replays_and_accepts_restarts() {
    let mut g = SequenceGuard::default();
    assert!(g.check(&Header::valid(1, 100, 0), 100, 0).is_ok());
    assert!(g.check(&Header::valid(2, 200, 0), 200, 0).is_ok());
    assert!(matches!(
        g.check(&Header::valid(2, 200, 0), 300, 0),
        Err(Reject::StaleSequence { .. })
    ));
    assert!(matches!(
        g.check(&Header::valid(1, 100, 0), 300, 0),
        Err(Reject::StaleSequence { .. })
    ));
    assert!(g.check(&Header::valid(5, 300, 0), 300, 0).is_ok());
    assert_eq!(g.gaps, 2);
    // stamp backwards with advancing seq
    assert_eq!(
        g.check(&Header::valid(6, 250, 0), 400, 0),
        Err(Reject::BadStamp)
    );
    // stamp in the future
    assert_eq!(
        g.check(&Header::valid(6, 10_000, 0), 400, 100),
        Err(Reject::BadStamp)
    );
    // restart: seq 1 with a newer stamp
    assert!(g.check(&Header::valid(1, 500, 0), 500, 0).is_ok());
    assert_eq!(g.restarts, 1);
}

fn arb_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        -10.0..10.0f64
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]
    /// Whatever arrives, an accepted state has the right count and finite, bounded values.
    #[test]
    fn accepted_states_are_sane(count in 0u32..40, wc in 0u32..10, flags_v in 0u32..32,
                                q in proptest::collection::vec(arb_f64(), MAX_JOINTS),
                                qd in proptest::collection::vec(arb_f64(), MAX_JOINTS)) {
        let mut s = JointState::zeroed();
        s.header.flags = flags_v;
        s.count = count;
        s.wrench_count = wc;
        s.q.copy_from_slice(&q);
        s.qd.copy_from_slice(&qd);
        let l = Limits::physical(7);
        if s.validate(&l).is_ok() {
            prop_assert_eq!(s.count, 7);
            prop_assert!(s.header.is_valid());
            prop_assert!(s.q[..7].iter().chain(&s.qd[..7]).all(|x| x.is_finite() && x.abs() <= 1e3));
        }
    }
}
