// A DOF named like another DOF's generated velocity state, through the derive.
#[derive(qov::Model)]
#[qov(mass wheel dof = zu mass = m)]
#[qov(mass hub dof = zu_dot mass = m)]
#[qov(spring k wheel -- ground)]
#[qov(spring kh = k hub -- wheel)]
struct Wheel {
    #[qov(10 kg)]
    m: f64,
    #[qov(1000 N/m)]
    k: f64,
}

fn main() {}
