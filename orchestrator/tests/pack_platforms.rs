//! `orchestrator pack --add-binaries PLATFORM=DIR`: binaries of other platforms merged into
//! the packed FMUs, checked before they go in. The second platform is a real second
//! Linux build: the C test FMUs cross-compiled with `i686-linux-gnu-gcc` (FMI 2.0 `linux32`,
//! lag.c) and `aarch64-linux-gnu-gcc` (FMI 3.0 `aarch64-linux`, gain3.c with every other
//! function of fmi3Functions.h added), which scripts/ensure-deps.sh installs. They stand in
//! for the models' own builds (a Rust cross build needs the target's standard library): the
//! merge checks the format, the architecture and the exports, not what the model computes.

mod common;

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::run_cli;
use formation_study::pack::{platforms, FmiVersion};

const LAG_C: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/c-fmu/lag.c");
const GAIN3_C: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fmi3-c/gain3.c");
const MODELS: [&str; 3] = ["uav", "ugv", "network"];

/// Compiles `sources` into a shared library `out` with the cross compiler `cc`; a missing
/// compiler fails with the install hint (ensure-deps installs it, so a skip would hide a
/// broken set-up).
fn cross_compile(cc: &str, package: &str, sources: &[&Path], defines: &[&str], out: &Path) {
    let mut child = {
        let _spawning = cosim::isolation::spawn_guard();
        Command::new(cc)
            .args(["-shared", "-fPIC", "-O2", "-o"])
            .arg(out)
            .args(sources)
            .args(defines.iter().map(|d| format!("-D{d}")))
            .arg("-lm")
            .spawn()
            .unwrap_or_else(|e| {
                panic!("cannot run {cc} ({e}): install it with scripts/ensure-deps.sh (Debian package {package})")
            })
    };
    assert!(child.wait().unwrap().success(), "{cc} failed on {sources:?}");
}

/// lag.c, an FMI 2.0 binary exporting all 34 functions, for 32-bit x86 Linux.
fn lag_i686(out: &Path, defines: &[&str]) {
    cross_compile(
        "i686-linux-gnu-gcc",
        "gcc-i686-linux-gnu",
        &[Path::new(LAG_C)],
        defines,
        out,
    );
}

/// gain3.c plus every function of fmi3Functions.h it does not define (each returning
/// fmi3Error), for `cc`'s architecture: a binary that exports the whole FMI 3.0 API. The
/// additions are weak symbols in a second file, so that gain3's own definitions win at link
/// time and neither file needs to know what the other defines.
fn gain3_full(cc: &str, package: &str, dir: &Path, out: &Path) {
    let mut c = String::from("/* every FMI 3.0 function, weak: gain3.c's definitions replace these */\n");
    for f in platforms::functions(FmiVersion::V3) {
        c.push_str(&format!(
            "__attribute__((visibility(\"default\"), weak)) int {f}(void) {{ return 3; /* fmi3Error */ }}\n"
        ));
    }
    let rest = dir.join("fmi3_rest.c");
    std::fs::write(&rest, c).unwrap();
    cross_compile(cc, package, &[Path::new(GAIN3_C), &rest], &[], out);
}

/// The entries of an archive, name -> bytes, in archive order.
fn entries(fmu: &Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut data = Vec::new();
            f.read_to_end(&mut data).unwrap();
            (f.name().to_owned(), data)
        })
        .collect()
}

/// `orchestrator pack ARGS --out OUT`; (exit code, stderr).
fn pack(dir: &Path, out: &Path, args: &[&str]) -> (i32, String) {
    let mut all = vec!["pack", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let (code, _, err) = run_cli(&all, dir);
    (code, err)
}

/// The archives of a merged pack are those of the plain pack with the added binary right
/// after the native one, and it holds exactly the file taken from DIR.
fn assert_merged(plain: &Path, merged: &Path, entry: &str, binary: &Path) {
    let mut want = entries(plain);
    let at = want.iter().position(|(n, _)| n.starts_with("binaries/")).unwrap() + 1;
    want.insert(at, (entry.to_owned(), std::fs::read(binary).unwrap()));
    let got = entries(merged);
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want), "{}", merged.display());
    assert!(got == want, "{}: an entry's bytes differ", merged.display());
}

/// `orchestrator simulate` of an FMU for a short while; it must run to the end.
fn simulate(dir: &Path, fmu: &Path) {
    let csv = dir.join(format!("{}.csv", fmu.file_stem().unwrap().to_string_lossy()));
    let (code, _, err) = run_cli(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--stop",
            "0.05",
            "--step",
            "0.001",
            "--out",
            csv.to_str().unwrap(),
        ],
        dir,
    );
    assert_eq!(code, 0, "simulate {}: {err}", fmu.display());
    assert!(std::fs::read_to_string(&csv).unwrap().lines().count() > 10);
}

#[test]
fn fmi2_pack_merges_a_linux32_build_next_to_linux64_and_the_fmus_still_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let bins = d.join("linux32");
    std::fs::create_dir(&bins).unwrap();
    // uav and ugv under cargo's names, network under the FMU's: both are accepted
    lag_i686(&bins.join("libuav.so"), &[]);
    std::fs::copy(bins.join("libuav.so"), bins.join("libugv.so")).unwrap();
    std::fs::copy(bins.join("libuav.so"), bins.join("network.so")).unwrap();
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/second.toml");
    let (code, err) = pack(d, &d.join("plain"), &["--scenario", scenario]);
    assert_eq!(code, 0, "{err}");
    let spec = format!("linux32={}", bins.display());
    let (code, err) = pack(
        d,
        &d.join("merged"),
        &["--scenario", scenario, "--add-binaries", &spec],
    );
    assert_eq!(code, 0, "{err}");
    for m in MODELS {
        let file = if m == "network" {
            "network.so".to_owned()
        } else {
            format!("lib{m}.so")
        };
        assert_merged(
            &d.join("plain").join(format!("{m}.fmu")),
            &d.join("merged").join(format!("{m}.fmu")),
            &format!("binaries/linux32/{m}.so"),
            &bins.join(file),
        );
        simulate(d, &d.join("merged").join(format!("{m}.fmu")));
    }
}

#[test]
fn fmi3_pack_merges_an_aarch64_build_next_to_x86_64_linux_and_the_fmus_still_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let bins = d.join("aarch64");
    std::fs::create_dir(&bins).unwrap();
    gain3_full(
        "aarch64-linux-gnu-gcc",
        "gcc-aarch64-linux-gnu",
        d,
        &bins.join("libuav_fmi3.so"),
    );
    for m in ["ugv", "network"] {
        std::fs::copy(bins.join("libuav_fmi3.so"), bins.join(format!("lib{m}_fmi3.so"))).unwrap();
    }
    let (code, err) = pack(d, &d.join("plain"), &["--fmi-version", "3"]);
    assert_eq!(code, 0, "{err}");
    let spec = format!("aarch64-linux={}", bins.display());
    let (code, err) = pack(
        d,
        &d.join("merged"),
        &["--fmi-version", "3", "--add-binaries", &spec],
    );
    assert_eq!(code, 0, "{err}");
    for m in MODELS {
        assert_merged(
            &d.join("plain").join(format!("{m}.fmu")),
            &d.join("merged").join(format!("{m}.fmu")),
            &format!("binaries/aarch64-linux/{m}.so"),
            &bins.join(format!("lib{m}_fmi3.so")),
        );
    }
    simulate(d, &d.join("merged").join("uav.fmu"));
}

#[test]
fn two_platforms_go_in_sorted_whatever_the_order_of_the_options() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (l32, a64) = (d.join("l32"), d.join("a64"));
    std::fs::create_dir(&l32).unwrap();
    std::fs::create_dir(&a64).unwrap();
    gain3_full(
        "i686-linux-gnu-gcc",
        "gcc-i686-linux-gnu",
        d,
        &l32.join("libuav_fmi3.so"),
    );
    gain3_full(
        "aarch64-linux-gnu-gcc",
        "gcc-aarch64-linux-gnu",
        d,
        &a64.join("libuav_fmi3.so"),
    );
    for dir in [&l32, &a64] {
        for m in ["ugv", "network"] {
            std::fs::copy(dir.join("libuav_fmi3.so"), dir.join(format!("lib{m}_fmi3.so"))).unwrap();
        }
    }
    let (s1, s2) = (
        format!("x86-linux={}", l32.display()),
        format!("aarch64-linux={}", a64.display()),
    );
    let v3 = ["--fmi-version", "3"];
    let (code, err) = pack(
        d,
        &d.join("a"),
        &[&v3[..], &["--add-binaries", &s1, "--add-binaries", &s2]].concat(),
    );
    assert_eq!(code, 0, "{err}");
    let (code, err) = pack(
        d,
        &d.join("b"),
        &[&v3[..], &["--add-binaries", &s2, "--add-binaries", &s1]].concat(),
    );
    assert_eq!(code, 0, "{err}");
    let a = entries(&d.join("a/uav.fmu"));
    let names: Vec<&str> = a
        .iter()
        .map(|(n, _)| n.as_str())
        .filter(|n| n.starts_with("binaries/"))
        .collect();
    assert_eq!(
        names,
        [
            "binaries/x86_64-linux/uav.so",
            "binaries/aarch64-linux/uav.so",
            "binaries/x86-linux/uav.so"
        ]
    );
    assert_eq!(
        std::fs::read(d.join("a/uav.fmu")).unwrap(),
        std::fs::read(d.join("b/uav.fmu")).unwrap()
    );
}

/// A refused pack exits 2 and writes no FMU.
fn refused(d: &Path, args: &[&str]) -> String {
    let out = d.join("out");
    let (code, err) = pack(d, &out, args);
    assert_eq!(code, 2, "{args:?}: {err}");
    let written: Vec<PathBuf> = std::fs::read_dir(&out)
        .map(|r| r.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    assert!(written.is_empty(), "{args:?} left {written:?}");
    err
}

#[test]
fn a_binary_missing_functions_is_refused_naming_them_the_file_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    lag_i686(&d.join("libuav.so"), &["OMIT_DOSTEP"]);
    let err = refused(d, &["--add-binaries", &format!("linux32={}", d.display())]);
    let file = d.join("libuav.so");
    for want in [
        "uav.fmu",
        &format!("{} refused as the linux32 binary", file.display()),
        "missing fmi2DoStep (1 of the 34 FMI 2.0 functions)",
        "cargo build --release -p fmu-uav-export --target i686-unknown-linux-gnu",
    ] {
        assert!(err.contains(want), "{want:?} not in {err}");
    }
    // an FMI 2.0 build given to an FMI 3.0 pack lacks every FMI 3.0 function
    lag_i686(&d.join("libuav_fmi3.so"), &[]);
    let err = refused(
        d,
        &[
            "--fmi-version",
            "3",
            "--add-binaries",
            &format!("x86-linux={}", d.display()),
        ],
    );
    assert!(
        err.contains("missing fmi3GetVersion, fmi3SetDebugLogging,")
            && err.contains("(75 of the 75 FMI 3.0 functions)"),
        "{err}"
    );
}

#[test]
fn a_binary_of_another_architecture_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // this build's own x86-64 library, offered as the aarch64 one
    let native = platforms_native_dir().join("libuav_fmi3.so");
    std::fs::copy(&native, d.join("libuav_fmi3.so")).unwrap();
    let err = refused(
        d,
        &[
            "--fmi-version",
            "3",
            "--add-binaries",
            &format!("aarch64-linux={}", d.display()),
        ],
    );
    assert!(
        err.contains("refused as the aarch64-linux binary: aarch64 ELF expected, found x86-64 ELF"),
        "{err}"
    );
    assert!(err.contains("--target aarch64-unknown-linux-gnu"), "{err}");
    // and an aarch64 one as 32-bit x86
    gain3_full(
        "aarch64-linux-gnu-gcc",
        "gcc-aarch64-linux-gnu",
        d,
        &d.join("libuav_fmi3.so"),
    );
    let err = refused(
        d,
        &[
            "--fmi-version",
            "3",
            "--add-binaries",
            &format!("x86-linux={}", d.display()),
        ],
    );
    assert!(err.contains("x86 ELF expected, found aarch64 ELF"), "{err}");
}

#[test]
fn a_binary_of_another_format_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let native = platforms_native_dir().join("libuav.so");
    std::fs::copy(&native, d.join("uav.dll")).unwrap();
    std::fs::copy(&native, d.join("libuav.dylib")).unwrap();
    let err = refused(d, &["--add-binaries", &format!("win64={}", d.display())]);
    assert!(
        err.contains(&format!(
            "{} refused as the win64 binary: x86-64 PE expected, found x86-64 ELF",
            d.join("uav.dll").display()
        )),
        "{err}"
    );
    let err = refused(d, &["--add-binaries", &format!("darwin64={}", d.display())]);
    assert!(
        err.contains("x86-64 or aarch64 Mach-O expected, found x86-64 ELF"),
        "{err}"
    );
    std::fs::write(d.join("uav.dll"), b"MZ but not really a library").unwrap();
    let err = refused(d, &["--add-binaries", &format!("win64={}", d.display())]);
    assert!(err.contains("x86-64 PE expected, found"), "{err}");
}

#[test]
fn an_unknown_or_wrong_version_platform_name_is_refused_with_the_valid_names() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let dir = d.display().to_string();
    let err = refused(d, &["--add-binaries", &format!("win65={dir}")]);
    assert!(err.contains("\"win65\" is not an FMI 2.0 platform with --fmi-version 2; the platforms are win64, win32, linux32, darwin64, darwin32"), "{err}");
    let err = refused(
        d,
        &["--fmi-version", "3", "--add-binaries", &format!("win64={dir}")],
    );
    assert!(err.contains("win64 is an FMI 2.0 platform folder: for FMI 3.0 write the tuple x86_64-windows, or pack with --fmi-version 2"), "{err}");
    assert!(err.contains("aarch64-linux"), "{err}");
    let err = refused(d, &["--add-binaries", &format!("aarch64-darwin={dir}")]);
    assert!(err.contains("aarch64-darwin is an FMI 3.0 platform tuple that FMI 2.0 has no folder for: pack with --fmi-version 3"), "{err}");
    let err = refused(d, &["--add-binaries", &format!("x86_64-windows={dir}")]);
    assert!(err.contains("for FMI 2.0 write the folder win64"), "{err}");
    // this build's own platform, twice, no DIR, not a folder
    let err = refused(d, &["--add-binaries", &format!("linux64={dir}")]);
    assert!(err.contains("linux64 is this build's own platform"), "{err}");
    let err = refused(
        d,
        &[
            "--fmi-version",
            "3",
            "--add-binaries",
            &format!("x86_64-linux={dir}"),
        ],
    );
    assert!(err.contains("x86_64-linux is this build's own platform"), "{err}");
    let spec = format!("win64={dir}");
    let err = refused(d, &["--add-binaries", &spec, "--add-binaries", &spec]);
    assert!(err.contains("win64 is given twice"), "{err}");
    let err = refused(d, &["--add-binaries", "win64"]);
    assert!(err.contains("expected PLATFORM=DIR"), "{err}");
    let err = refused(d, &["--add-binaries", &format!("win64={dir}/nothing")]);
    assert!(err.contains("is not a folder"), "{err}");
}

#[test]
fn a_missing_file_is_refused_naming_the_fmu_the_platform_the_paths_tried_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let err = refused(
        d,
        &[
            "--fmi-version",
            "3",
            "--add-binaries",
            &format!("x86_64-windows={}", d.display()),
        ],
    );
    let want = format!(
        "uav.fmu: no x86_64-windows binary in {0}: tried {1} and {2}; put the x86_64-windows build of fmu-uav-export3 there (`cargo build --release -p fmu-uav-export3 --target x86_64-pc-windows-msvc` writes it to target/x86_64-pc-windows-msvc/release/uav_fmi3.dll)",
        d.display(),
        d.join("uav_fmi3.dll").display(),
        d.join("uav.dll").display()
    );
    assert!(err.contains(&want), "{want}\nnot in\n{err}");
}

/// The folder of this build's FMU libraries.
fn platforms_native_dir() -> PathBuf {
    formation_study::pack::library_dir_for(FmiVersion::V3).unwrap()
}
