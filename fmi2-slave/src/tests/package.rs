//! `.fmu` packaging: the entries, their contents and permissions, reproducible bytes.

use std::io::Read;
use std::path::Path;

use super::{tiny_description, TempDir};
use crate::package::{write_fmu, FmuPackage};

/// Writes the tiny model's archive with `binary` as its shared library.
fn pack(dir: &Path, binary: &Path, out_name: &str) -> Result<std::path::PathBuf, String> {
    let desc = tiny_description();
    let out = dir.join("nested").join(out_name);
    let pkg = FmuPackage {
        desc: &desc,
        binary,
        documentation: "<p>The tiny test model.</p>".into(),
        resources: vec![("graph/edges.csv".into(), b"1,2\n".to_vec())],
    };
    write_fmu(&pkg, &out)?;
    Ok(out)
}

fn fake_binary(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("libtiny.so");
    std::fs::write(&p, b"\x7fELF not really").unwrap();
    p
}

fn entry(zip: &mut zip::ZipArchive<std::fs::File>, name: &str) -> Vec<u8> {
    let mut f = zip.by_name(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut buf = Vec::new();
    f.read_to_end(&mut buf).unwrap();
    buf
}

#[test]
fn archive_holds_model_description_binary_documentation_and_resources() {
    let dir = TempDir::new();
    let out = pack(dir.path(), &fake_binary(dir.path()), "tiny.fmu").unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut names: Vec<&str> = zip.file_names().collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "binaries/linux64/tiny.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/graph/edges.csv"
        ],
        "the binary is named after the model identifier, paths use forward slashes"
    );
    assert_eq!(
        entry(&mut zip, "modelDescription.xml"),
        tiny_description().to_xml().into_bytes()
    );
    assert_eq!(entry(&mut zip, "binaries/linux64/tiny.so"), b"\x7fELF not really");
    assert_eq!(entry(&mut zip, "resources/graph/edges.csv"), b"1,2\n");
    let html = String::from_utf8(entry(&mut zip, "documentation/index.html")).unwrap();
    assert!(html.contains("<p>The tiny test model.</p>"), "{html}");
    assert!(
        html.contains("Tiny &amp; &lt;small&gt;"),
        "the model name is escaped"
    );
    assert!(html.contains(&tiny_description().guid));
    assert!(
        html.contains("<code>gain2</code>"),
        "the variable table is listed"
    );
    let mode = |zip: &mut zip::ZipArchive<_>, n: &str| zip.by_name(n).unwrap().unix_mode().unwrap() & 0o777;
    assert_eq!(mode(&mut zip, "binaries/linux64/tiny.so"), 0o755);
    assert_eq!(mode(&mut zip, "modelDescription.xml"), 0o644);
    let left: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["tiny.fmu"], "the temporary file became the archive");
}

#[test]
fn archive_bytes_are_identical_across_writes() {
    let dir = TempDir::new();
    let bin = fake_binary(dir.path());
    let a_path = pack(dir.path(), &bin, "a.fmu").unwrap();
    let b_path = pack(dir.path(), &bin, "b.fmu").unwrap();
    let (a, b) = (std::fs::read(&a_path).unwrap(), std::fs::read(&b_path).unwrap());
    assert!(a == b, "the same input gives the same archive");
    // Not the clock's time (which two quick writes could share): the fixed 1980-01-01.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&a_path).unwrap()).unwrap();
    for i in 0..zip.len() {
        let f = zip.by_index(i).unwrap();
        assert_eq!(f.last_modified(), Some(zip::DateTime::default()), "{}", f.name());
    }
}

#[test]
fn missing_binary_is_reported_with_the_build_advice_and_writes_nothing() {
    let dir = TempDir::new();
    let err = pack(dir.path(), &dir.path().join("libmissing.so"), "tiny.fmu").unwrap_err();
    assert!(
        err.contains("libmissing.so") && err.contains("cargo build"),
        "{err}"
    );
    assert!(!dir.path().join("nested").exists(), "no archive, no folder");
}
