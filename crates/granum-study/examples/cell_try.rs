use granum_study::cell::*;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (w, l, h, v, ts) = (args[0], args[1], args[2], args[3], args[4]);
    let mut spec = CellSpec::paper(0.5, 0.0, 0.0);
    spec.width = w;
    spec.length = l;
    spec.height = h;
    spec.n_wall_stage = (w * l * 1.8 * h) as usize;
    spec.n_flow = (w * l * h) as usize;
    spec.wall_velocity = v;
    spec.shear_time = ts;
    let t0 = std::time::Instant::now();
    let mut run = CellRun::start(spec).unwrap();
    let mut steps = 0u64;
    loop {
        let pr = run.advance(2000).unwrap();
        steps += 2000;
        let o = run.observables();
        if let Progress::StageDone { finished, settled } = pr {
            println!(
                "{:>7.1}s stage {} done settled={} t={:.1} free={} fixed={} bed={:.2} cpp={:.2}",
                t0.elapsed().as_secs_f64(),
                finished.name(),
                settled,
                o.time,
                o.n_free,
                o.n_fixed,
                o.bed_height,
                o.diagnostics.contacts_per_particle
            );
            if run.stage == Stage::Done {
                break;
            }
        } else if steps % 20000 == 0 {
            println!(
                "  {:>7.1}s {} t={:.1} ekin={:.3e} eel={:.3e} fR={:.3} fL={:.3} bed={:.2}",
                t0.elapsed().as_secs_f64(),
                o.stage.name(),
                o.time,
                o.diagnostics.e_kin_trans,
                o.diagnostics.e_el(),
                o.wall_force_y_right,
                o.wall_force_y_left,
                o.bed_height
            );
        }
    }
}
