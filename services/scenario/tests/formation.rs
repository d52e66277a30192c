//! `[formation]`: a valid file's members and defaults, and located errors.

use scenario::{Scenario, ScenarioErrors};

fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(scenario) => panic!("expected errors, loaded {scenario:?}"),
        Err(errors) => errors,
    }
}

/// A drone of the fleet; `extra` lines go into its table.
fn member(name: &str, y: f64, extra: &str) -> String {
    format!(
        "[[vehicles]]\nname = \"{name}\"\nmodel = \"bebop\"\n\
         initial = {{ position = [0.0, {y}, 2.0] }}\n\
         [vehicles.sensors.mocap]\n{extra}\n[vehicles.control]\nkind = \"formation\"\n"
    )
}

fn file(formation: &str, vehicles: &str) -> String {
    format!(
        "name = \"t\"\nduration_s = 30.0\n\n[world]\n\
         bounds = {{ min = [-5.0, -5.0, 0.0], max = [20.0, 5.0, 5.0] }}\n\n\
         {vehicles}\n[formation]\n{formation}\n"
    )
}

fn fleet() -> String {
    member("leader", 0.0, "[vehicles.sensors.depth_camera]")
        + &member("w1", 1.0, "")
        + &member("w2", -1.0, "")
}

#[test]
fn a_valid_formation_lists_its_members_leader_first_with_the_defaults() {
    let text = file(
        "leader = \"leader\"\nworkers = [\"w1\", \"w2\"]\ngoal = [15.0, 0.0, 2.0]",
        &fleet(),
    );
    let scenario = Scenario::from_str(&text, "x.toml").unwrap();
    let formation = scenario.formation.unwrap();
    assert_eq!(
        formation.members().collect::<Vec<_>>(),
        ["leader", "w1", "w2"]
    );
    assert_eq!(
        (
            formation.goal_tolerance_m,
            formation.arc_deg,
            formation.sample_period_s,
            formation.settle_s
        ),
        (1.2, 90.0, 0.2, 2.0)
    );
}

#[test]
fn a_member_that_cannot_fly_the_formation_is_located_at_its_entry() {
    // The leader without a camera, a worker that is a QDrone, a worker twice,
    // an unknown one, a goal outside the lab, an arc beyond 180°, a regroup
    // settling beyond Fig. 15's 2 s.
    let vehicles = member("leader", 0.0, "")
        + &member("w1", 1.0, "")
        + "[[vehicles]]\nname = \"q\"\nmodel = \"qdrone\"\n\
           initial = { position = [0.0, 2.0, 0.0] }\n[vehicles.sensors.mocap]\n";
    let text = file(
        "leader = \"leader\"\nworkers = [\"w1\", \"q\", \"w1\", \"ghost\"]\n\
         goal = [30.0, 0.0, 2.0]\narc_deg = 200.0\nsettle_s = 3.0",
        &vehicles,
    );
    let errors = errors_of(&text);
    let message = |field: &str| {
        errors
            .for_field(field)
            .unwrap_or_else(|| panic!("no error at {field}: {errors}"))
            .to_string()
    };
    assert!(message("formation.leader").contains("depth_camera"));
    assert!(message("formation.workers[1]").contains("bebop"));
    assert!(message("formation.workers[2]").contains("listed twice"));
    assert!(message("formation.workers[3]").contains("no vehicle named \"ghost\""));
    assert!(errors.for_field("formation.goal").is_some(), "{errors}");
    assert!(message("formation.arc_deg").contains("180"));
    assert!(message("formation.settle_s").contains('2'));
    // Located at the `leader` key, the line after `[formation]`.
    let line = text.lines().position(|l| l == "[formation]").unwrap() + 1;
    let at = message("formation.leader");
    assert!(at.starts_with(&format!("x.toml:{}:", line + 1)), "{at}");
}

#[test]
fn formation_metrics_and_members_need_the_table() {
    let text = format!(
        "name = \"t\"\nduration_s = 30.0\n\n[world]\n\
         bounds = {{ min = [-5.0, -5.0, 0.0], max = [20.0, 5.0, 5.0] }}\n\n{}\n\
         [[checks]]\nname = \"c\"\nmetric = \"formation_mode_switches\"\nmin = 1\n",
        member("w1", 1.0, "")
    );
    let errors = errors_of(&text);
    assert!(
        errors
            .for_field("checks[0].metric")
            .is_some_and(|e| e.to_string().contains("[formation]")),
        "{errors}"
    );
    assert!(
        errors
            .for_field("vehicles[0].control.kind")
            .is_some_and(|e| e.to_string().contains("no [formation] lists it")),
        "{errors}"
    );
}
