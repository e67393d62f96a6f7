use flexasm::import;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let l = import::load_document(std::path::Path::new(&a[1])).unwrap();
    let asm = &l.assembly;
    let idx = |n: &str| asm.parts.iter().position(|p| p.name == n).unwrap();
    let (from, to) = (idx(&a[2]), idx(&a[3]));
    let v: Vec<f64> = a[4]
        .split(',')
        .map(|x| x.parse::<f64>().unwrap() / 1000.0)
        .collect();
    let p = asm.parts[to].pose.inverse()
        * asm.parts[from].pose
        * nalgebra::Point3::new(v[0], v[1], v[2]);
    println!("{:?}", (p.coords * 1000.0).as_slice());
}
