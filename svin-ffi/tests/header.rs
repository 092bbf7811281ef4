//! `include/svin.h` is what cbindgen makes of svin-ffi today, with `svin-ffi/cbindgen.toml`.
//! A stale header fails with the first differing line; `SVIN_WRITE_HEADER=1 cargo test -p
//! svin-ffi --test header` rewrites it.

use std::path::Path;

#[test]
fn header_is_current() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let header_path = crate_dir.join("../include/svin.h");
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("svin-ffi/cbindgen.toml parses");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).expect("cbindgen writes UTF-8");

    if std::env::var_os("SVIN_WRITE_HEADER").is_some() {
        std::fs::write(&header_path, &generated).expect("include/svin.h is writable");
        return;
    }
    let current = std::fs::read_to_string(&header_path).expect("include/svin.h is readable");
    if current != generated {
        let (line, (want, have)) = generated
            .lines()
            .zip(current.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .unwrap_or((
                generated.lines().count().min(current.lines().count()),
                ("<end of file>", "<end of file>"),
            ));
        panic!(
            "include/svin.h is stale at line {}:\n  header:    {have}\n  generated: {want}\n\
             regenerate it with `SVIN_WRITE_HEADER=1 cargo test -p svin-ffi --test header`",
            line + 1
        );
    }
}
