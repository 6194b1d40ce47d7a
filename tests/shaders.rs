//! Every WGSL kernel parses and validates with naga: no GPU needed.

#[test]
fn every_kernel_validates_with_naga() {
    for (name, _) in flip::sim::shaders::kernels() {
        let src = flip::sim::shaders::source(name);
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

/// Every .wgsl file under src/ (the pass folders).
fn wgsl_files() -> Vec<std::path::PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "wgsl") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    files
}

#[test]
fn every_wgsl_file_is_listed() {
    // Every .wgsl under the pass folders is a kernel of its group's table,
    // but for the helpers (placed around kernels, not kernels).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = wgsl_files();
    assert!(files.len() > 30, "found {} WGSL files", files.len());
    for f in files {
        let rel = f.strip_prefix(root).unwrap().display().to_string();
        let text = std::fs::read_to_string(&f).unwrap();
        if rel.contains("/passes/lattice/") || flip::sim::shaders::HELPERS.contains(&text.as_str())
        {
            continue;
        }
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        assert!(
            flip::sim::shaders::kernels()
                .chain(flip::shallow::passes::kernels())
                .any(|(n, _)| n == stem),
            "{rel} is not in its group's WGSL table (sim::passes, shallow::passes)"
        );
    }
}

/// What a WGSL file declares in group 0, binding by binding (naga).
fn wgsl_bindings(name: &str) -> Vec<Option<flip::gpu::Binding>> {
    use flip::gpu::Binding;
    let src = flip::sim::shaders::source(name);
    let module = naga::front::wgsl::parse_str(&src).expect("parses");
    let mut out: Vec<Option<Binding>> = Vec::new();
    for (_, var) in module.global_variables.iter() {
        let Some(rb) = &var.binding else { continue };
        assert_eq!(rb.group, 0, "{name}: binding in group {}", rb.group);
        let b = match var.space {
            naga::AddressSpace::Uniform => Binding::Uniform,
            naga::AddressSpace::Storage { access } => Binding::Storage {
                read_only: !access.contains(naga::StorageAccess::STORE),
            },
            other => panic!("{name}: binding {} in {other:?}", rb.binding),
        };
        let i = rb.binding as usize;
        if out.len() <= i {
            out.resize(i + 1, None);
        }
        out[i] = Some(b);
    }
    out
}

/// Each kernel's bindings are declared twice, in its WGSL and in the Rust
/// list its pass type builds the layout from: every kernel a world builds
/// (all three solvers on the adapter, flood columns and bed friction on) must agree with its shader, binding
/// for binding, read-only or read-write, and every shader must be built.
#[test]
fn every_kernel_is_built_with_the_bindings_its_wgsl_declares() {
    use flip::gpu::kernel::{declared, RO, RW};
    let gpu = flip::gpu::GpuContext::new().expect("a GPU adapter (lavapipe)");
    for solver in ["jacobi", "cg", "mgpcg"] {
        let json = format!(
            r#"{{ "domain": {{ "min": [0,0,0], "max": [0.5,0.25,0.25], "cell_size": 0.0625 }},
                 "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [0.125,0.25,0.125] }} }} ],
                 "pressure": {{ "solver": "{solver}", "backend": "gpu" }}, "physics": {{ "manning_n": {n} }},
                 "whitewater": {{ "enabled": {ww} }} }}"#,
            // Bed friction (a pass only rough beds record) and the
            // whitewater on one of them.
            n = if solver == "mgpcg" { 0.03 } else { 0.0 },
            ww = solver == "mgpcg"
        );
        let scene = flip::scene::Scene::parse(&json, std::path::Path::new("t.json")).unwrap();
        let solids = flip::collision::build(&scene, std::path::Path::new(".")).unwrap();
        let mut world = flip::sim::FlipWorld::new(&gpu, &scene, &solids).unwrap();
        world.enable_flood_columns();
    }
    // The microbenchmark's kernel (benches/floors.rs builds it with this list).
    let _ = flip::sim::shaders::kernel(&gpu.device, "bench_stream", &[RO, RW]);
    let built = declared();
    for (name, rust) in &built {
        let wgsl = wgsl_bindings(name);
        let wgsl: Vec<_> = wgsl
            .iter()
            .enumerate()
            .map(|(i, b)| b.unwrap_or_else(|| panic!("{name}.wgsl: binding {i} missing")))
            .collect();
        assert_eq!(
            &wgsl, rust,
            "{name}: WGSL declares {wgsl:?}, Rust builds {rust:?}"
        );
    }
    for (name, _) in flip::sim::shaders::kernels() {
        assert!(
            built.iter().any(|(n, _)| *n == name),
            "{name}.wgsl is never built by a world: its bindings go unchecked"
        );
    }
}

/// The shared constants exist once (src/sim/contract.rs): a shader that
/// declares one of them again would shadow the contract's value, and the
/// prelude's values are the Rust constants.
#[test]
fn shared_constants_are_declared_only_by_the_contract() {
    let names = flip::sim::contract::wgsl_names();
    assert!(names.iter().any(|n| n == "FLUID_MIN_DENSITY"));
    let files = wgsl_files();
    assert!(files.len() > 30, "found {} WGSL files", files.len());
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        for n in &names {
            assert!(
                !text.contains(&format!("const {n}:")),
                "{} declares {n}: it is defined once, in src/sim/contract.rs",
                path.display()
            );
        }
    }
    // naga reads the prelude's values as the Rust constants.
    let module = naga::front::wgsl::parse_str(&flip::sim::contract::wgsl_prelude()).unwrap();
    let value = |name: &str| -> naga::Literal {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{name} not in the prelude"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(l) => l,
            ref e => panic!("{name}: {e:?}"),
        }
    };
    use flip::sim::contract as c;
    assert_eq!(
        value("FLUID_MIN_DENSITY"),
        naga::Literal::F32(c::FLUID_MIN_DENSITY)
    );
    assert_eq!(value("THETA_MIN"), naga::Literal::F32(c::THETA_MIN));
    assert_eq!(value("THETA_MAX"), naga::Literal::F32(c::THETA_MAX));
    assert_eq!(value("VMAX"), naga::Literal::F32(c::VMAX));
    assert_eq!(value("RELAX_STEP"), naga::Literal::F32(c::RELAX_STEP));
    assert_eq!(value("SPRAY"), naga::Literal::U32(c::cell::SPRAY));
    assert_eq!(
        value("SLOT_OVERFLOW"),
        naga::Literal::U32(c::slot::OVERFLOW as u32)
    );
}

/// `Params` is declared in Rust (src/sim/params.rs) and in common.wgsl:
/// naga's layout of the WGSL struct must put every member at the Rust
/// field's offset, with the same size.
#[test]
fn params_layout_matches_the_rust_struct() {
    use flip::sim::params::Params;
    use std::mem::offset_of;
    let src = flip::sim::shaders::source("p2g_scatter");
    let module = naga::front::wgsl::parse_str(&src).unwrap();
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("Params"))
        .expect("struct Params in common.wgsl");
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("Params is not a struct");
    };
    let rust: &[(&str, usize)] = &[
        ("origin", offset_of!(Params, origin)),
        ("gravity", offset_of!(Params, gravity)),
        ("dims", offset_of!(Params, dims)),
        ("face_off", offset_of!(Params, face_off)),
        ("h", offset_of!(Params, h)),
        ("inv_h", offset_of!(Params, inv_h)),
        ("dt", offset_of!(Params, dt)),
        ("flip_ratio", offset_of!(Params, flip_ratio)),
        ("density_correction", offset_of!(Params, density_correction)),
        ("rest_density", offset_of!(Params, rest_density)),
        ("fixed_scale", offset_of!(Params, fixed_scale)),
        ("collision_margin", offset_of!(Params, collision_margin)),
        ("ghost_fluid", offset_of!(Params, ghost_fluid)),
        ("relax_to_target", offset_of!(Params, relax_to_target)),
        ("open_faces", offset_of!(Params, open_faces)),
        ("manning_n", offset_of!(Params, manning_n)),
        ("solver_cells", offset_of!(Params, solver_cells)),
        ("motion", offset_of!(Params, motion)),
    ];
    let wgsl: Vec<(String, usize)> = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
        .collect();
    let rust: Vec<(String, usize)> = rust.iter().map(|(n, o)| (n.to_string(), *o)).collect();
    assert_eq!(wgsl, rust, "Params members (name, offset): WGSL vs Rust");
    assert_eq!(*span as usize, std::mem::size_of::<Params>(), "Params size");
}

/// naga's layout of a WGSL struct of kernel `kernel`: (member, offset), size.
fn wgsl_layout(kernel: &str, name: &str) -> (Vec<(String, usize)>, usize) {
    let src = flip::sim::shaders::source(kernel);
    let module = naga::front::wgsl::parse_str(&src).unwrap();
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} in {kernel}"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let m = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
        .collect();
    (m, *span as usize)
}

/// The whitewater's `Whitewater` and `Diffuse` (diffuse.wgsl) against
/// `WhitewaterParams` and `Diffuse` (src/sim/passes/whitewater/mod.rs).
#[test]
fn whitewater_layouts_match_the_rust_structs() {
    use flip::sim::whitewater::{Diffuse, WhitewaterParams as W};
    use std::mem::offset_of;
    let rust: Vec<(String, usize)> = [
        ("expected", offset_of!(W, expected)),
        ("serial", offset_of!(W, serial)),
        ("count", offset_of!(W, count)),
        ("capacity", offset_of!(W, capacity)),
        ("trapped_air", offset_of!(W, trapped_air)),
        ("wave_crest", offset_of!(W, wave_crest)),
        ("energy", offset_of!(W, energy)),
        ("lifetime", offset_of!(W, lifetime)),
        ("drag", offset_of!(W, drag)),
        ("bubble_drag", offset_of!(W, bubble_drag)),
        ("buoyancy", offset_of!(W, buoyancy)),
        ("pad", offset_of!(W, pad)),
    ]
    .iter()
    .map(|(n, o)| (n.to_string(), *o))
    .collect();
    for kernel in [
        "whitewater_potential",
        "whitewater_emit",
        "whitewater_advance",
    ] {
        let (m, span) = wgsl_layout(kernel, "Whitewater");
        assert_eq!(m, rust, "{kernel}: Whitewater members (name, offset)");
        assert_eq!(span, std::mem::size_of::<W>(), "Whitewater size");
    }
    let (m, span) = wgsl_layout("whitewater_emit", "Diffuse");
    let rust: Vec<(String, usize)> = [
        ("pos", offset_of!(Diffuse, pos)),
        ("vel", offset_of!(Diffuse, vel)),
        ("tag", offset_of!(Diffuse, tag)),
    ]
    .iter()
    .map(|(n, o)| (n.to_string(), *o))
    .collect();
    assert_eq!(m, rust, "Diffuse members (name, offset)");
    assert_eq!(span, std::mem::size_of::<Diffuse>(), "Diffuse size");
}
