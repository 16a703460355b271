//! The delay queue against a reference model: earliest release first, push order among equals,
//! refusal when full, never more than its capacity.

use proptest::prelude::*;
use tandem_relay::{DelayQueue, QueueFull};

#[derive(Debug, Clone)]
enum Op {
    Push(u64),
    PopDue(u64),
    Pop,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (0u64..50).prop_map(Op::Push),
        2 => (0u64..60).prop_map(Op::PopDue),
        1 => Just(Op::Pop),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn matches_reference_model(cap in 1usize..20, ops in proptest::collection::vec(op(), 0..300)) {
        let mut q = DelayQueue::<u32>::with_capacity(cap);
        // Reference: (release, push order, item), kept sorted on demand.
        let mut model: Vec<(u64, u32, u32)> = Vec::new();
        let mut order = 0u32;
        for o in ops {
            match o {
                Op::Push(r) => {
                    let res = q.push(r, r / 2, order);
                    if model.len() < cap {
                        prop_assert_eq!(res, Ok(()));
                        model.push((r, order, order));
                    } else {
                        prop_assert_eq!(res, Err(QueueFull));
                    }
                    order += 1;
                }
                Op::PopDue(_) | Op::Pop => {
                    model.sort();
                    let (now, got) = match o {
                        Op::PopDue(n) => (n, q.pop_due(n)),
                        _ => (u64::MAX, q.pop()),
                    };
                    let want = model.first().copied().filter(|m| m.0 <= now);
                    match want {
                        Some(m) => {
                            model.remove(0);
                            let e = got.expect("model has a due item");
                            prop_assert_eq!((e.release_ns, e.arrival_ns, e.item), (m.0, m.0 / 2, m.2));
                        }
                        None => prop_assert!(got.is_none()),
                    }
                }
            }
            prop_assert_eq!(q.len(), model.len());
            prop_assert_eq!(q.is_full(), model.len() == cap);
            prop_assert_eq!(q.peek_release_ns(), model.iter().map(|m| m.0).min());
        }
    }
}
