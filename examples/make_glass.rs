//! Write a tapered pint glass as a closed OBJ (the beer scenes' glass):
//! `cargo run --release --example make_glass -- OUT.obj [wall] [base]`
//! (wall and base thickness in m; default 3 mm and 8 mm). The inside is 3 cm
//! in radius at the floor and 4.3 cm at the rim, 15 cm above the floor,
//! whose middle is the origin; y is up.
fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "pint_glass.obj".into());
    let wall: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0.003);
    let base: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0.008);
    let (r0, r1, h): (f64, f64, f64) = (0.03, 0.043, 0.15);
    // The wall's thickness measured across the slanted wall.
    let slant = ((r1 - r0) / h).atan();
    let t = wall / slant.cos();
    let profile = [[0.0, -base], [r0 + t, -base], [r1 + t, h], [r1, h], [r0, 0.0], [0.0, 0.0]];
    let mesh = froth::geometry::lathe(&profile, 96);
    froth::formats::obj_mesh::write_obj(&mesh, std::path::Path::new(&out)).expect("write the glass");
    println!("{out}: {} vertices, {} triangles", mesh.vertices.len(), mesh.triangles.len());
}
