//! Property test: the discrete projection (19)/Definition 1 keeps every estimate inside its
//! bounds under adversarial (huge, sign-flipping, finite) update signals and step sizes.

use nalgebra::{SVector, Vector1};
use proptest::prelude::*;
use tandem_daemon::laws::adaptive::projection_step;

const P: usize = 6;

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e300..1e300f64,
        -10.0..10.0f64,
        Just(0.0),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]
    #[test]
    fn estimates_stay_in_bounds(
        lo in prop::collection::vec(-100.0..100.0f64, P),
        width in prop::collection::vec(0.0..50.0f64, P),
        start in prop::collection::vec(0.0..1.0f64, P),
        rates in prop::collection::vec(1e-6..1e6f64, P),
        signals in prop::collection::vec(prop::collection::vec(finite(), P), 1..40),
        dts in prop::collection::vec(prop_oneof![1e-6..0.1f64, Just(0.0), Just(-1.0), Just(1e9)], 1..40),
    ) {
        let lower = SVector::<f64, P>::from_column_slice(&lo);
        let upper = lower + SVector::<f64, P>::from_column_slice(&width);
        let mut theta = lower + (upper - lower).component_mul(&SVector::from_column_slice(&start));
        let rate = SVector::<f64, P>::from_column_slice(&rates);
        for (k, s) in signals.iter().enumerate() {
            let s = SVector::<f64, P>::from_column_slice(s);
            projection_step(&mut theta, &s, &rate, &lower, &upper, dts[k % dts.len()]);
            for i in 0..P {
                prop_assert!(theta[i].is_finite());
                prop_assert!(theta[i] >= lower[i] && theta[i] <= upper[i],
                    "θ̂[{i}] = {} outside [{}, {}]", theta[i], lower[i], upper[i]);
            }
        }
    }

    /// Inside the bounds and away from them, the step is exactly the Euler step ϱ s dt.
    #[test]
    fn interior_step_is_euler(s in -1.0..1.0f64, rate in 0.1..2.0f64) {
        let mut theta = Vector1::new(0.0);
        projection_step(&mut theta, &Vector1::new(s), &Vector1::new(rate),
            &Vector1::new(-1.0), &Vector1::new(1.0), 1e-3);
        prop_assert!((theta[0] - rate * s * 1e-3).abs() < 1e-15);
    }
}
