//! The on-board decision's quality goal on the host: the on-board decision's window (budget
//! `ONBOARD_BUDGET`, GA `ONBOARD_SEARCH`, exactly what the firmware computes), evaluated with
//! every parcel, scores within 0.02 of the best window the host finds with a large budget
//! (`REFERENCE_BUDGET` parcels, GA `REFERENCE_SEARCH`), also evaluated with every parcel.
//! `cropdust release-timing --quality` prints the same figures.

use cropdust_core::timing::{
    Method, Onboard, Pass, Planner, REFERENCE_BUDGET, REFERENCE_SEARCH, onboard_decision,
};

type Host = Planner<f32, 64, 32, 4096, 64>;

#[test]
fn onboard_window_is_within_0_02_of_the_host_reference() {
    let pass = Pass::<f32>::builtin();
    let mut onboard = Box::new(Onboard::EMPTY);
    onboard.init(&pass).unwrap();
    let d = onboard_decision(&mut onboard, &pass).unwrap();
    assert_eq!(d.method, Method::Shortcut);

    let mut host = Box::new(Host::EMPTY);
    host.init(&pass).unwrap();
    let mut fan = vec![[0.0_f32; 2]; REFERENCE_BUDGET as usize];
    let q = host
        .quality(&pass, &d, REFERENCE_BUDGET, REFERENCE_SEARCH, &mut fan)
        .unwrap();
    println!(
        "on-board ({}, {}) every-parcel Pi {}; reference ({}, {}) every-parcel Pi {}; gap {}",
        d.t_i, d.t_f, q.decision_pi, q.reference.t_i, q.reference.t_f, q.reference_pi, q.gap
    );
    assert!(q.gap <= 0.02, "gap {} > 0.02: {q:?}", q.gap);
    // The budget's estimate is biased (fewer parcels cover fewer targets), so the budgeted Pi
    // of the decision is above its every-parcel Pi; the check is on the every-parcel values.
    assert!(q.decision_pi <= d.pi);
    assert!(q.reference_pi >= 0.0 && q.reference_pi <= 2.0);
}
