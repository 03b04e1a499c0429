//! With the `logger` feature: compiles the C shim behind [`logger`](src/logger.rs), since stable
//! Rust cannot define a C-variadic function.

fn main() {
    #[cfg(feature = "logger")]
    {
        println!("cargo:rerun-if-changed=src/logger.c");
        cc::Build::new()
            .file("src/logger.c")
            .warnings(true)
            .extra_warnings(true)
            .compile("fmi2sys_logger");
    }
}
