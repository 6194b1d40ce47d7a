//! Every WGSL kernel parses and validates with naga: no GPU needed.

#[test]
fn every_kernel_validates_with_naga() {
    for (name, _) in flip::gpu::shaders::KERNELS {
        let src = flip::gpu::shaders::source(name);
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}.wgsl does not validate: {e:?}"));
    }
}

#[test]
fn every_wgsl_file_is_listed() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        let stem = name.trim_end_matches(".wgsl");
        // Preludes shared by kernels, not kernels.
        if stem == "common" || stem == "surface" {
            continue;
        }
        assert!(
            flip::gpu::shaders::KERNELS.iter().any(|(n, _)| *n == stem),
            "shaders/{name} is not in gpu::shaders::KERNELS"
        );
    }
}
