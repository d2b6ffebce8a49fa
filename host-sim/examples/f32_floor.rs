use handctl_core::grasp::tracking::{CASE_1, Contact, Surface, TrackState, Tracker};
use nalgebra::{Matrix3, Vector3};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let s = handctl_host_sim::grasp::scenario::GraspScenario::load(std::path::Path::new(&path))
        .unwrap();
    let truth = handctl_host_sim::grasp::truth::ground_truth(&s).unwrap();
    let quant: f64 = std::env::args()
        .nth(2)
        .map(|v| v.parse().unwrap())
        .unwrap_or(0.0);
    let st = truth.steps[0].state;
    let c32 = |v: Vector3<f64>| v.map(|x| x as f32);
    let start = TrackState::<f32> {
        position: c32(st.position),
        orientation: st.orientation.map(|x| x as f32),
        contacts: st.contacts.map(|c| Contact {
            alpha: c.alpha as f32,
            beta: c.beta as f32,
            eta: c.eta as f32,
            zeta: c.zeta as f32,
        }),
        q: st.q.map(|f| f.map(|v| v as f32)),
    };
    let fingers = truth
        .fingers
        .map(|f| handctl_core::kinematics::FingerGeometry::<f32> {
            kind: f.kind,
            base: c32(f.base),
            gamma: f.gamma as f32,
            lengths: f.lengths.map(|v| v as f32),
            fingertip_radius: f.fingertip_radius as f32,
        });
    let surfaces = truth.surfaces.map(|s| match s {
        Surface::Cylinder { radius } => Surface::Cylinder {
            radius: radius as f32,
        },
        Surface::Sphere { radius } => Surface::Sphere {
            radius: radius as f32,
        },
        Surface::BoxFace { side, half_width } => Surface::BoxFace {
            side: side as f32,
            half_width: half_width as f32,
        },
    });
    let mut t32 = Tracker::new(fingers, surfaces, CASE_1, start);
    let mut t64 = Tracker::new(truth.fingers, truth.surfaces, CASE_1, st);
    let lsb = (300.0f64 / 4096.0).to_radians();
    let (mut w32, mut w64) = (0.0f64, 0.0f64);
    for step in &truth.steps[1..] {
        let q = step.state.q.map(|f| {
            f.map(|v| {
                if quant > 0.0 {
                    (v / (lsb * quant)).round() * lsb * quant
                } else {
                    v
                }
            })
        });
        let o32 = t32.step(q.map(|f| f.map(|v| v as f32)));
        let o64 = t64.step(q);
        let e32 = handctl_host_sim::grasp::run::rotation_error_deg(
            &o32.orientation.map(|x| x as f64),
            &step.state.orientation,
        );
        let e64 = handctl_host_sim::grasp::run::rotation_error_deg(
            &o64.orientation,
            &step.state.orientation,
        );
        w32 = w32.max(e32);
        w64 = w64.max(e64);
        let _ = Matrix3::<f64>::identity();
    }
    println!("worst orientation f32 {w32:.4} deg, f64 {w64:.4} deg");
}
