//! `evtms fmu`: the library is checked before packing, the output is a file written whole.

use super::*;

#[test]
fn the_library_must_be_an_elf_shared_object_exporting_fmi() {
    let d = scratch("fmu-lib");
    let o = d.join("x.fmu");
    let script = put(&d, "script.so", "#!/bin/sh\necho not a library\n");
    let empty = put(&d, "empty.so", "");
    let cases: &[(&str, &[&str])] = &[
        (&script, &["not an ELF file"]),
        (&empty, &["not an ELF file"]),
        ("/bin/sh", &["does not export the FMI functions"]),
        ("/nonexistent/lib.so", &["no such file"]),
        (d.to_str().unwrap(), &["--lib"]),
    ];
    for (lib, words) in cases {
        let r = run(&["fmu", "--layout", "B3", "--lib", lib, "-o", &s(&o)]).go();
        r.usage(words);
        assert!(!r.stderr.contains("ZipWriter"), "{}", r.stderr);
        only(&d, &["empty.so", "script.so"]);
    }
    // a real C library is an ELF shared object, but not an FMU's
    if let Some(libc) = ["/lib/x86_64-linux-gnu/libc.so.6", "/usr/lib/x86_64-linux-gnu/libc.so.6"]
        .iter()
        .find(|p| Path::new(p).exists())
    {
        run(&["fmu", "--layout", "B3", "--lib", libc, "-o", &s(&o)]).go().usage(&["does not export", "fmi3DoStep"]);
    }
    only(&d, &["empty.so", "script.so"]);
}

#[test]
fn the_output_is_a_new_fmu_file_written_whole() {
    let d = scratch("fmu-out");
    let dir = d.join("folder");
    std::fs::create_dir(&dir).unwrap();
    run(&["fmu", "--layout", "B3", "-o", &s(&dir)]).go().usage(&["is a folder"]);
    only(&dir, &[]);
    let dir_fmu = d.join("folder.fmu");
    std::fs::create_dir(&dir_fmu).unwrap();
    run(&["fmu", "--layout", "B3", "-o", &s(&dir_fmu)]).go().usage(&["is a folder"]);
    run(&["fmu", "--layout", "B3", "-o", &s(&d.join("nodir").join("x.fmu"))]).go().usage(&["does not exist"]);
    run(&["fmu", "--layout", "B3", "-o", &s(&d.join("x.zip"))]).go().usage(&[".fmu"]);
    only(&d, &["folder", "folder.fmu"]);
    let o = d.join("b3.fmu");
    let r = run(&["fmu", "--layout", "B3", "-o", &s(&o)]).timeout(60).go();
    r.ok();
    let bytes = std::fs::read(&o).unwrap();
    assert_eq!(&bytes[..2], b"PK", "a zip");
    // an existing FMU is kept unless --force
    run(&["fmu", "--layout", "B1", "-o", &s(&o)]).go().usage(&["exists", "--force"]);
    assert_eq!(std::fs::read(&o).unwrap(), bytes);
    run(&["fmu", "--layout", "B1", "--fmi", "2", "-o", &s(&o), "--force"]).timeout(60).go().ok();
    assert_ne!(std::fs::read(&o).unwrap(), bytes);
    only(&d, &["b3.fmu", "folder", "folder.fmu"]);
}
