//! With the `gym` feature (alias `mujoco`), the binaries embed the Python that pyo3 was configured against;
//! an rpath to its library directory makes them load that Python (and its site-packages, where
//! `gymnasium` and `mujoco` live) rather than whichever libpython the loader finds first.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "gym")]
    {
        let config = pyo3_build_config::get();
        if let Some(dir) = config.lib_dir() {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
