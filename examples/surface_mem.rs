//! Peak memory of each phase of `froth surface` on one frame:
//! `cargo run --release --example surface_mem -- SCENE OUT`.
use froth::formats::particles::read_particle_ply;

fn hwm() -> String {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let get = |k: &str| {
        s.lines().find(|l| l.starts_with(k)).unwrap_or("").split_whitespace().nth(1).unwrap_or("?").to_string()
    };
    format!("peak {} KB, now {} KB", get("VmHWM:"), get("VmRSS:"))
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    eprintln!("start: {}", hwm());
    let l = froth::scene::load(std::path::Path::new(&a[1]), None, &[]).unwrap();
    let p = froth::stages::cache::particles_path(std::path::Path::new(&a[2]), 1);
    let pf = read_particle_ply(&p).unwrap();
    eprintln!("read particles: {}", hwm());
    let input = froth::stages::cache::surface_input(&l.scene, &pf, &p).unwrap();
    drop(pf);
    eprintln!("input: {}", hwm());
    let prm = froth::stages::surface::params(&l.scene);
    let grid = froth::surface::field::Grid::build(
        &froth::surface::field::FieldInput { walls: &[], x: &input.x, share: &input.share, materials: 1, volume: 1e-6 },
        prm.cube,
        prm.radius,
        0.5,
    );
    eprintln!("grid ({} blocks): {}", grid.blocks.len(), hwm());
    let marched = froth::surface::tets::march(&grid);
    eprintln!("march ({} vertices): {}", marched.pos.len(), hwm());
    drop((grid, marched));
    let s = froth::surface::reconstruct(&input, &prm);
    eprintln!("reconstruct: {}", hwm());
    let m = &s.meshes[0].1;
    let r = froth::surface::check(&m.pos, &m.tris, 0.0);
    eprintln!("check ({}): {}", r.is_closed_manifold(), hwm());
    let mut sink = std::io::sink();
    froth::formats::mesh::write_obj("polar", m, &mut sink).unwrap();
    eprintln!("obj: {}", hwm());
}
