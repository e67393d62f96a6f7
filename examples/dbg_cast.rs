use flexasm::analyze::{collider, to_pose, to_vector};
use flexasm::import;
use parry3d::query::{cast_shapes, ShapeCastOptions};
fn main() {
    let p = std::env::args().nth(1).unwrap();
    let a: String = std::env::args().nth(2).unwrap();
    let b: String = std::env::args().nth(3).unwrap();
    let dir: Vec<f64> = std::env::args()
        .nth(4)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let len: f64 = std::env::args().nth(5).unwrap().parse().unwrap();
    let ero: f64 = std::env::args()
        .nth(6)
        .map(|x| x.parse().unwrap())
        .unwrap_or(0.0002);
    let l = import::load_document(std::path::Path::new(&p)).unwrap();
    let asm = &l.assembly;
    let idx = |n: &str| asm.parts.iter().position(|p| p.name == n).unwrap();
    let (ia, ib) = (idx(&a), idx(&b));
    let Some(flexasm::model::Shape::Mesh { mesh, .. }) = &asm.parts[ia].shape else {
        panic!()
    };
    let d = nalgebra::Vector3::new(dir[0], dir[1], dir[2]);
    let e = mesh.eroded(ero).unwrap();
    let cb = collider(&asm.parts[ib]).unwrap();
    let pb = cb.world(&asm.parts[ib].pose);
    let start = nalgebra::Translation3::from(-d * len) * asm.parts[ia].pose;
    let opts = ShapeCastOptions {
        max_time_of_impact: len as f32,
        target_distance: 0.0,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: true,
    };
    let hit = cast_shapes(
        &to_pose(&start),
        to_vector(&d),
        &e,
        &pb,
        parry3d::math::Vector::ZERO,
        cb.shape(),
        opts,
    )
    .unwrap();
    if let Some(h) = hit {
        let t = h.time_of_impact as f64;
        let at = nalgebra::Translation3::from(d * t) * start;
        let w1 = at
            * nalgebra::Point3::new(
                h.witness1.x as f64,
                h.witness1.y as f64,
                h.witness1.z as f64,
            );
        let w1m = asm.parts[ia].pose.inverse() * (nalgebra::Translation3::from(d * (len - t)) * w1);
        println!(
            "toi {:.4} witness1 world {:?} in mover frame at final {:?}",
            t,
            w1.coords.map(|x| (x * 1e4).round() / 10.0).as_slice(),
            w1m.coords.map(|x| (x * 1e4).round() / 10.0).as_slice()
        );
        println!("witness2 local {:?}", h.witness2);
        for back in [0.0, 0.0001, 0.0005, 0.001, 0.002] {
            let q = nalgebra::Translation3::from(-d * back) * at;
            let dist = parry3d::query::distance(&to_pose(&q), &e, &pb, cb.shape()).unwrap();
            let inter =
                parry3d::query::intersection_test(&to_pose(&q), &e, &pb, cb.shape()).unwrap();
            println!(
                "  {back}: distance {:.5} intersect {}",
                dist.distance, inter.intersecting
            );
        }
    } else {
        println!("no hit");
    }
}
