//! `MAGNETS_COMMIT`: the git commit the binary was built from (`magnets --version`; "unknown"
//! outside a git checkout, as in a crates.io package), so that a results file can name the
//! commit of the binary that measured it. Uncommitted changes do not show in it. (A new commit
//! reruns this script, and cargo then rebuilds the library too: about a minute and a half here.)
//!
//! With the `gym` feature (alias `mujoco`), the binaries embed the Python that pyo3 was configured against;
//! an rpath to its library directory makes them load that Python (and its site-packages, where
//! `gymnasium` and `mujoco` live) rather than whichever libpython the loader finds first.

use std::process::Command;

/// `git ARGS`' first line of output, if git runs and succeeds here.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok().filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&out.stdout).lines().next()?.trim().to_string())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let commit = git(&["rev-parse", "--short=7", "HEAD"]);
    println!("cargo:rustc-env=MAGNETS_COMMIT={}", commit.as_deref().unwrap_or("unknown"));
    if commit.is_some() {
        // a new commit or a checkout moves HEAD or the branch it names
        // (a path that does not exist would rerun this script on every build)
        let branch = git(&["symbolic-ref", "-q", "HEAD"]);
        for path in ["HEAD", "packed-refs"].into_iter().chain(branch.as_deref()) {
            if let Some(p) = git(&["rev-parse", "--git-path", path]).filter(|p| std::path::Path::new(p).exists()) {
                println!("cargo:rerun-if-changed={p}");
            }
        }
    }
    #[cfg(feature = "gym")]
    {
        let config = pyo3_build_config::get();
        if let Some(dir) = config.lib_dir() {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
