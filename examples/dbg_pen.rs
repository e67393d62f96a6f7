use flexasm::analyze::{collider, to_pose};
use flexasm::import;
fn main() {
    let p = std::env::args().nth(1).unwrap();
    let pairs: Vec<(String, String)> = std::env::args()
        .skip(2)
        .map(|s| {
            let (a, b) = s.split_once(',').unwrap();
            (a.into(), b.into())
        })
        .collect();
    let l = import::load_document(std::path::Path::new(&p)).unwrap();
    let asm = &l.assembly;
    let idx = |n: &str| asm.parts.iter().position(|p| p.name == n).unwrap();
    for (a, b) in pairs {
        let (ia, ib) = (idx(&a), idx(&b));
        let Some(flexasm::model::Shape::Mesh { mesh, .. }) = &asm.parts[ia].shape else {
            continue;
        };
        let cb = collider(&asm.parts[ib]).unwrap();
        let pb = cb.world(&asm.parts[ib].pose);
        let pa = to_pose(&asm.parts[ia].pose);
        let mut depth = None;
        for k in [0.0002, 0.0004, 0.0006, 0.0008, 0.001, 0.0015, 0.002] {
            let e = mesh.eroded(k).unwrap();
            let hit = parry3d::query::intersection_test(&pa, &e, &pb, cb.shape()).unwrap();
            if !hit.intersecting {
                depth = Some(k);
                break;
            }
        }
        println!("{a} vs {b}: free at final pose with erosion {:?} m", depth);
    }
}
