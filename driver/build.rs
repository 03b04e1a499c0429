//! Compiles the C shim that implements FMI 2.0's C-variadic logger callback
//! (stable Rust cannot define a C-variadic function).

fn main() {
    println!("cargo:rerun-if-changed=src/fmi/logger.c");
    cc::Build::new()
        .file("src/fmi/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("hpis_anneal_logger");
}
