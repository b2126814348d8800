fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    match qov_core::load(&path, &text) {
        Ok(m) => {
            let s = qov_core::assembly::assemble(&m).unwrap();
            println!("{s}");
            for e in &s.equations {
                println!("{}\n{}", e.text, e.latex);
            }
            let o: Vec<String> = s.states.clone();
            println!("C:\n{}", s.c.to_table(&o));
            println!("Du:\n{}", s.du.to_table(&s.controls));
            println!("Dw:\n{}", s.dw.to_table(&s.roads));
        }
        Err(d) => println!("{}", d.render()),
    }
}
