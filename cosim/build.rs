//! Compiles the FMU logger callback (src/fmu/logger.c): it is variadic, which stable Rust
//! cannot define.

fn main() {
    println!("cargo:rerun-if-changed=src/fmu/logger.c");
    cc::Build::new()
        .file("src/fmu/logger.c")
        .std("c99")
        .warnings(true)
        .extra_warnings(true)
        .compile("cosim_fmu_logger");
}
