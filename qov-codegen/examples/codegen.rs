fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let m = qov_core::load(&path, &text).unwrap();
    let s = qov_core::assembly::assemble(&m).unwrap();
    let t = qov_codegen::generate(&m, &s, &Default::default()).unwrap();
    println!("{}", qov_codegen::pretty(&t).unwrap());
}
