fn main() {
    eprintln!("sweep: not yet wired");
    std::process::exit(2);
}
