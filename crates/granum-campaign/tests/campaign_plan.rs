//! Table 1 as data: presets, named and distinct points, names and directories.

use std::collections::HashSet;

use granum_campaign::{Campaign, Coef, Friction, NamedPoint, Plan, PointParams, Preset};

fn c(s: &str) -> Coef {
    s.parse().unwrap()
}

#[test]
fn paper_preset_has_66_named_and_63_distinct_points() {
    let plan = Plan::new(Preset::Paper);
    assert_eq!(plan.named_count(), 66);
    assert_eq!(plan.distinct_count(), 63);
    let shared: Vec<_> = plan.distinct.iter().filter(|d| d.is_shared()).collect();
    assert_eq!(shared.len(), 1, "only (0.5, 0, 0) is shared");
    assert_eq!(shared[0].names(), ["A_0.5", "B_0", "C_0", "F_0"]);
    assert_eq!(shared[0].dir_name(), "ms0.5_mr0_mt0");
    // Every member count adds up.
    let members: usize = plan.distinct.iter().map(|d| d.members.len()).sum();
    assert_eq!(members, 66);
    // Directory names are unique.
    let dirs: HashSet<String> = plan.distinct.iter().map(|d| d.dir_name()).collect();
    assert_eq!(dirs.len(), 63);
    // D_0 and E_0 extend C and B to the value 10 and are their own points.
    let d0 = plan
        .distinct_of(&NamedPoint::parse("D_0").unwrap())
        .unwrap();
    assert_eq!(d0.dir_name(), "ms0.5_mr0_mt10");
    assert_eq!(d0.names(), ["D_0"]);
    let e0 = plan
        .distinct_of(&NamedPoint::parse("E_0").unwrap())
        .unwrap();
    assert_eq!(e0.dir_name(), "ms0.5_mr10_mt0");
    eprintln!(
        "paper plan: {} named, {} distinct",
        plan.named_count(),
        plan.distinct_count()
    );
}

#[test]
fn quick_and_smoke_presets() {
    let q = Plan::new(Preset::Quick);
    assert_eq!((q.named_count(), q.distinct_count()), (18, 15));
    for camp in Campaign::ALL {
        let v: Vec<String> = q
            .named
            .iter()
            .filter(|p| p.campaign == camp)
            .map(|p| p.value.to_string())
            .collect();
        assert_eq!(v, ["0", "0.5", "1"], "campaign {camp}");
    }
    let s = Plan::new(Preset::Smoke);
    assert_eq!((s.named_count(), s.distinct_count()), (7, 5));
    let names: Vec<String> = s.named.iter().map(NamedPoint::name).collect();
    assert_eq!(names, ["A_0", "A_0.5", "A_1", "B_0", "B_1", "C_0", "C_1"]);
    let dirs: Vec<String> = s.distinct.iter().map(|d| d.dir_name()).collect();
    for d in [
        "ms0_mr0_mt0",
        "ms0.5_mr0_mt0",
        "ms1_mr0_mt0",
        "ms0.5_mr1_mt0",
        "ms0.5_mr0_mt1",
    ] {
        assert!(dirs.contains(&d.to_string()), "{d}");
    }
    eprintln!(
        "quick plan: {}/{}; smoke plan: {}/{}",
        q.named_count(),
        q.distinct_count(),
        s.named_count(),
        s.distinct_count()
    );
}

#[test]
fn table_1_parameters() {
    let f = |name: &str| NamedPoint::parse(name).unwrap().friction();
    let tr = |a: &str, b: &str, cc: &str| Friction::new(c(a), c(b), c(cc));
    assert_eq!(f("A_0.3"), tr("0.3", "0", "0"));
    assert_eq!(f("B_0.7"), tr("0.5", "0.7", "0"));
    assert_eq!(f("C_0.2"), tr("0.5", "0", "0.2"));
    assert_eq!(f("D_0.3"), tr("0.5", "0.3", "10"));
    assert_eq!(f("E_0.9"), tr("0.5", "10", "0.9"));
    assert_eq!(f("F_0.4"), tr("0.5", "0.4", "0.4"));
    // A_0.5 = B_0 = C_0 = F_0.
    assert_eq!(f("A_0.5"), f("B_0"));
    assert_eq!(f("B_0"), f("C_0"));
    assert_eq!(f("C_0"), f("F_0"));
}

#[test]
fn names_and_directories_parse_back() {
    for preset in Preset::ALL {
        let plan = Plan::new(preset);
        for p in &plan.named {
            let name = p.name();
            assert_eq!(NamedPoint::parse(&name).unwrap(), *p, "{name}");
        }
        for d in &plan.distinct {
            assert_eq!(Friction::from_dir_name(&d.dir_name()).unwrap(), d.friction);
        }
    }
    assert_eq!(NamedPoint::parse("D_0.3").unwrap().name(), "D_0.3");
    assert_eq!(NamedPoint::parse("B_1").unwrap().value, Coef::from_int(1));
    for bad in ["G_1", "A0.5", "A_", "A_-1", "A_1e-1", "AB_1", "A_0.0001"] {
        assert!(NamedPoint::parse(bad).is_err(), "{bad}");
    }
    for bad in [
        "ms0.5_mr0",
        "ms0.5_mr0_mt0_x",
        "mr0_ms0_mt0",
        "ms0.5_mr_mt0",
    ] {
        assert!(Friction::from_dir_name(bad).is_err(), "{bad}");
    }
}

#[test]
fn values_are_exact_decimals() {
    // 0.1 * 3 != 0.3 in f64, but the coefficient of tenths 3 is the one written "0.3".
    assert_ne!(0.1 * 3.0, 0.3);
    assert_eq!(Coef::from_tenths(3), c("0.3"));
    assert_eq!(Coef::from_f64(0.1 * 3.0), Some(c("0.3")));
    assert_eq!(Coef::from_f64(0.1234), None);
    for (s, shown) in [
        ("0", "0"),
        ("0.50", "0.5"),
        ("1.000", "1"),
        ("10", "10"),
        ("0.25", "0.25"),
        ("0.125", "0.125"),
    ] {
        assert_eq!(c(s).to_string(), shown);
    }
    assert_eq!(Coef::from_tenths(1).as_f64(), 0.1);
    assert!("1.0001".parse::<Coef>().is_err());
    assert!("1.".parse::<Coef>().is_err());
    assert!(".5".parse::<Coef>().is_err());
    // Paper values 0, 0.1, ..., 1 as exact tenths.
    let v: Vec<String> = Preset::Paper
        .values(Campaign::A)
        .iter()
        .map(Coef::to_string)
        .collect();
    assert_eq!(
        v,
        ["0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"]
    );
}

#[test]
fn params_json_round_trip() {
    let plan = Plan::new(Preset::Quick);
    let d = plan
        .distinct_of(&NamedPoint::parse("B_0").unwrap())
        .unwrap();
    let p = d.params();
    let json = p.to_json();
    assert!(
        json.contains("\"mu_s\": 0.5") && json.contains("\"mu_t\": 0.0"),
        "{json}"
    );
    assert!(json.contains("\"dir\": \"ms0.5_mr0_mt0\""));
    let back = PointParams::from_json(&json).unwrap();
    assert_eq!(back, p);
    assert_eq!(back.friction(), d.friction);
    assert_eq!(back.names, ["A_0.5", "B_0", "C_0", "F_0"]);
    // Strings and numbers are both accepted; 0.30000000000000004 is 0.3.
    let s = r#"{"schema_version":1,"mu_s":"0.5","mu_r":0.30000000000000004,"mu_t":10,"dir":"x","names":[]}"#;
    let q = PointParams::from_json(s).unwrap();
    assert_eq!(q.friction(), Friction::new(c("0.5"), c("0.3"), c("10")));
    assert!(PointParams::from_json(
        r#"{"schema_version":1,"mu_s":0.12345,"mu_r":0,"mu_t":0,"dir":"x","names":[]}"#
    )
    .is_err());
}

#[test]
fn dry_run_text_and_run_order() {
    let plan = Plan::new(Preset::Paper);
    let text = plan.describe();
    assert!(
        text.contains("66 named points, 63 distinct parameter sets"),
        "{text}"
    );
    assert!(
        text.contains("A_0.5    ms0.5_mr0_mt0           shared with B_0, C_0, F_0"),
        "{text}"
    );
    assert!(text.contains("ms0.5_mr0_mt0          A_0.5 = B_0 = C_0 = F_0"));
    assert!(text.contains("campaign F: vary mu_r = mu_t (mu_s = 0.5), 11 points"));
    assert_eq!(text.matches("shared with").count(), 4);
    // Run order: the endpoints 0 and 1 of every campaign come first (12 names, 10 runs,
    // the shared point first), then 0.5 (the 5 not yet run).
    let order = plan.run_order();
    let first: Vec<String> = order[..11].iter().map(|d| d.names().join("=")).collect();
    eprintln!("paper run order, first 11: {first:?}");
    assert_eq!(order[0].dir_name(), "ms0.5_mr0_mt0");
    let is_end = |v: Coef| v == Coef::ZERO || v == Coef::from_int(1);
    assert!(order[..10]
        .iter()
        .all(|d| d.members.iter().any(|m| is_end(m.value))));
    assert!(order[10..15]
        .iter()
        .all(|d| d.members.iter().all(|m| m.value == c("0.5"))));
    assert!(order[15..].iter().all(|d| d
        .members
        .iter()
        .all(|m| !is_end(m.value) && m.value != c("0.5"))));
    let all: HashSet<String> = order.iter().map(|d| d.dir_name()).collect();
    assert_eq!(all.len(), 63);
    eprintln!("{}", Plan::new(Preset::Smoke).describe());
}

#[test]
fn custom_plans_and_presets_by_name() {
    let p = Plan::custom(
        "mine",
        &[(Campaign::D, vec![c("0.3"), c("0.3"), c("0.35")])],
    );
    assert_eq!(p.named_count(), 2);
    assert_eq!(p.distinct[0].dir_name(), "ms0.5_mr0.3_mt10");
    assert_eq!("quick".parse::<Preset>().unwrap(), Preset::Quick);
    assert!("huge".parse::<Preset>().is_err());
}

#[test]
fn a_selection_runs_the_shared_point_once_and_refuses_unknown_names() {
    let plan = Plan::new(Preset::Quick);
    let pts = [
        NamedPoint::parse("A_0.5").unwrap(),
        NamedPoint::parse("B_0").unwrap(),
        NamedPoint::parse("B_1").unwrap(),
    ];
    let sel = plan.select(&pts, &[]).unwrap();
    let dirs: Vec<String> = sel.iter().map(|d| d.dir_name()).collect();
    assert_eq!(dirs.len(), 2, "A_0.5 and B_0 are one run: {dirs:?}");
    assert!(dirs.contains(&"ms0.5_mr0_mt0".to_string()));
    assert!(dirs.contains(&"ms0.5_mr1_mt0".to_string()));
    // a campaign: its three values, the shared 0 included
    let c = plan.select(&[], &[Campaign::C]).unwrap();
    assert_eq!(c.len(), 3);
    // union of both, no duplicates
    let both = plan.select(&pts, &[Campaign::C]).unwrap();
    assert_eq!(both.len(), 4);
    // nothing selected: everything
    assert_eq!(plan.select(&[], &[]).unwrap().len(), plan.distinct_count());
    // a value the quick plan does not run
    let e = plan
        .select(&[NamedPoint::parse("B_0.3").unwrap()], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("B_0.3") && e.contains("quick"), "{e}");
}
