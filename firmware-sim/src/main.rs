//! Host replanning simulator and parity checker (see README).

fn main() {
    eprintln!("firmware-sim: not implemented yet");
    std::process::exit(2);
}
