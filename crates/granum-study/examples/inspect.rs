fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap());
    let m = granum_study::campaign::read_metrics(&dir).unwrap();
    let (_s, f) = granum_study::point::window_fields(&dir, &m).unwrap();
    for name in [
        "skew_stress",
        "contact_stress",
        "stress",
        "pressure",
        "sqrt_k2_over_p",
        "k2",
    ] {
        let fl = f.get(name).unwrap();
        let mx = fl.values.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        println!("{name}: max |.| = {mx:e}");
    }
    println!("skew_max {:?} at x {}", m.skew_max, m.x_at_skew_max);
    println!("profile {:?}", m.profile);
}
