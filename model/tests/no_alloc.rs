//! The hot paths allocate nothing: a counting global allocator around each call.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{SMatrix, SVector, Vector2, Vector3, Vector4};
use tandem_model::*;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCS.with(|c| c.get());
    let r = std::hint::black_box(f());
    (ALLOCS.with(|c| c.get()) - before, r)
}

macro_rules! assert_no_alloc {
    ($name:expr, $e:expr) => {{
        let _ = $e; // warm-up
        let (n, _) = allocations(|| $e);
        assert_eq!(n, 0, "{} allocated {} times", $name, n);
    }};
}

#[test]
fn hot_paths_do_not_allocate() {
    // The counter itself works.
    let (n, _) = allocations(|| vec![1u8; 16]);
    assert!(n >= 1, "counting allocator is not active");

    let c = gen3_chain();
    let q = SVector::<f64, 7>::from_fn(|i, _| 0.3 * i as f64 - 0.8);
    let qd = SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64);
    let a = SVector::<f64, 7>::from_fn(|i, _| 0.5 - 0.1 * i as f64);
    let base = BaseMotion::default();
    let fr = c.frames(&q);
    assert_no_alloc!("gen3 FK+J", {
        let fr = c.frames(&q);
        c.jacobian(&fr)
    });
    assert_no_alloc!("gen3 J̇", c.jacobian_dot(&fr, &qd));
    assert_no_alloc!("gen3 RNEA", c.rnea(&q, &qd, &a, &base));
    assert_no_alloc!("gen3 CRBA", c.mass_matrix(&fr));
    assert_no_alloc!("gen3 C", c.coriolis_matrix(&fr, &qd));
    assert_no_alloc!("gen3 G", c.gravity_torque(&fr));
    assert_no_alloc!("gen3 forward dynamics", c.forward_dynamics(&q, &qd, &a));
    assert_no_alloc!("gen3 regressor", {
        let mut y = SMatrix::<f64, 7, GEN3_PARAMS>::zeros();
        c.regressor_into(&fr, &qd, &qd, &a, &mut y, 0).map(|_| y)
    });
    assert_no_alloc!("∇H", manipulability_gradient(&c, &fr));
    assert_no_alloc!("σ_min", min_singular_value(&c.position_jacobian(&fr)));

    let w = Wmm::default();
    let qr = q_re0();
    let v = SVector::<f64, 11>::from_fn(|i, _| 0.2 * (i as f64).cos());
    let vd = SVector::<f64, 11>::from_fn(|i, _| 0.1 * i as f64);
    assert_no_alloc!("wmm J_1re", w.j1(&qr));
    assert_no_alloc!("wmm terms", w.terms(&qr, &v));
    assert_no_alloc!("wmm J_2re", w.j2(&qr));
    assert_no_alloc!("wmm J̇_1re v", w.j1_dot_v(&qr, &v));
    assert_no_alloc!("wmm M_re", w.mass_matrix(&qr));
    assert_no_alloc!("wmm C_re", w.coriolis_matrix(&qr, &v));
    assert_no_alloc!("wmm G_re", w.gravity(&qr));
    assert_no_alloc!("wmm inverse dynamics", w.inverse_dynamics(&qr, &v, &vd));
    assert_no_alloc!(
        "wmm forward dynamics",
        w.forward_dynamics(&qr, &v, &vd, &Vector3::zeros())
    );
    assert_no_alloc!(
        "wmm prescribed wheels",
        w.forward_dynamics_prescribed_wheels(
            &qr,
            &v,
            &Vector4::zeros(),
            &SVector::<f64, 7>::zeros(),
            &Vector3::zeros()
        )
    );
    assert_no_alloc!("wmm regressor", w.regressor(&qr, &v, &v, &vd));
    assert_no_alloc!("wmm ∇H", {
        let fr = w.arm.frames(&Wmm::q_ma(&qr));
        manipulability_gradient(&w.arm, &fr)
    });
    let j1 = w.j1(&qr);
    assert_no_alloc!("pinv + projectors", {
        let j1p = pinv(&j1);
        j1p.map(|p| null_projector(&j1, &p))
    });
    assert_no_alloc!(
        "damped pinv",
        damped_pinv(
            &(w.j2(&qr) * SMatrix::<f64, 11, 11>::identity()),
            &SMatrix::<f64, 11, 11>::identity(),
            0.05
        )
    );
    let env = EnvironmentImpedance::<3>::isotropic(1.0, 10.0, 100.0);
    assert_no_alloc!("impedance regressor", {
        let y =
            ImpedanceRegressor::<11, 3>::new(&j1, &Vector3::zeros(), &v, &vd, &Vector3::zeros());
        let (m, d, k) = env.diagonals();
        y.apply(&m, &d, &k)
    });

    let ph = Phantom::default();
    let q3 = Vector3::new(0.1, 0.2, 0.3);
    assert_no_alloc!("phantom regressor", ph.regressor(&q3, &q3, &q3, &q3));
    assert_no_alloc!("phantom FD", ph.forward_dynamics(&q3, &q3, &q3, &q3));
    let pg = Pantograph::default();
    let t = Vector2::new(1.0, 2.1);
    assert_no_alloc!("pantograph regressor", pg.regressor(&t, &t, &t, &t));
    assert_no_alloc!("pantograph FD", pg.forward_dynamics(&t, &t, &t, &t));
}
