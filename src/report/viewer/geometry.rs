//! What the viewer draws besides the beams' curves, read from the scene
//! and resolved on the model: each joint and spring by its points, rigid
//! bodies by their shapes, the ground points. Points are written as the
//! page evaluates them from the coordinates, the same way
//! [`Point::position`] does:
//!
//! - `{"g": [x, y]}`: a ground point (m), or a direction fixed in the ground;
//! - `{"n": i}`: coordinates `i, i + 1` (a beam node, a point mass);
//! - `{"r": i, "l": [x, y]}`: `(q_i, q_{i+1}) + R(q_{i+2}) l` (a rigid-body point);
//! - `{"a": i, "l": [x, y]}`: `R(q_i) l` (a direction fixed in a rigid body);
//! - `{"b": i, "w": [w1, w2, w3, w4]}`: `sum_k w_k (q_{i+2k}, q_{i+2k+1})`
//!   (a point inside a beam element, cubic Hermite weights).

use serde_json::{Value, json};

use crate::error::Result;
use crate::model::{Force, Model, Point, SensorKind};
use crate::scene::{BodyDef, Coordinate, JointDef, NodeRef, Scene};

/// `p` as the page reads it.
pub(super) fn point(p: &Point) -> Value {
    match *p {
        Point::Ground(g) => json!({ "g": g }),
        Point::Node(i) => json!({ "n": i }),
        Point::Rigid { dof, local } => json!({ "r": dof, "l": local }),
        Point::Axis { angle, local } => json!({ "a": angle, "l": local }),
        Point::Beam { dof, weights } => json!({ "b": dof, "w": weights }),
    }
}

/// The point a scene reference names, resolved on the model.
fn resolve(
    model: &Model,
    location: &str,
    body: &str,
    node: Option<i64>,
    s: Option<f64>,
    p: Option<[f64; 2]>,
) -> Result<Point> {
    let at = NodeRef {
        body: body.to_string(),
        node,
        s,
        point: p,
    };
    model.point(location, &at)
}

/// A joint's points: its body's, and for a revolute, weld or prismatic
/// joint the other end's (a ground point or another body's point).
fn ends(model: &Model, location: &str, def: &JointDef) -> Result<Vec<Point>> {
    let (body, node, s, p, ground, to) = match def {
        JointDef::Clamp { body, node } => {
            return Ok(vec![resolve(
                model,
                location,
                body,
                Some(*node),
                None,
                None,
            )?]);
        }
        JointDef::Driver(d) => {
            return Ok(vec![resolve(model, location, &d.body, d.node, None, None)?]);
        }
        JointDef::Revolute(j) | JointDef::Weld(j) => {
            (&j.body, j.node, j.s, j.point, j.ground, j.to.as_ref())
        }
        JointDef::Prismatic(j) => (&j.body, j.node, j.s, j.point, j.ground, j.to.as_ref()),
    };
    let mut points = vec![resolve(model, location, body, node, s, p)?];
    match (ground, to) {
        (Some(g), _) => points.push(Point::Ground(g)),
        (None, Some(to)) => points.push(model.point(&format!("{location}.to"), to)?),
        (None, None) => {}
    }
    Ok(points)
}

/// One drawn joint: `{"type", "name", "points"}` with the points of
/// [`ends`]; a prismatic joint with its `"axis"` (a direction, see the
/// module documentation), a driver with its `"coordinate"`.
fn joint(location: &str, def: &JointDef, points: &[Point], model: &Model) -> Result<Value> {
    let mut v = json!({
        "name": location,
        "points": points.iter().map(point).collect::<Vec<_>>(),
    });
    let (kind, key, extra) = match def {
        JointDef::Clamp { .. } => ("clamp", "", Value::Null),
        JointDef::Revolute(_) => ("revolute", "", Value::Null),
        JointDef::Weld(_) => ("weld", "", Value::Null),
        JointDef::Prismatic(j) => {
            let norm = j.axis[0].hypot(j.axis[1]);
            let local = [j.axis[0] / norm, j.axis[1] / norm];
            let axis = match (&j.ground, &j.to) {
                (None, Some(to)) => Point::Axis {
                    angle: model
                        .rigid_body(&format!("{location}.to"), &to.body)?
                        .offset
                        + 2,
                    local,
                },
                _ => Point::Ground(local),
            };
            ("prismatic", "axis", point(&axis))
        }
        JointDef::Driver(d) => {
            let c = match d.coordinate {
                Coordinate::X => "x",
                Coordinate::Y => "y",
                Coordinate::Angle => "angle",
            };
            ("driver", "coordinate", json!(c))
        }
    };
    v["type"] = json!(kind);
    if !key.is_empty() {
        v[key] = extra;
    }
    Ok(v)
}

/// The drawing's fixed parts, as the page's `geometry` object:
/// `joints`, `springs` (`{"name", "a", "b"}`), `rotational` (a coil at a
/// rigid body's centre, `{"name", "at"}`), `rigids` (per rigid body of
/// [`Model::rigids`], in order: `{"name", "offset", "shape"}` with the
/// scene's [`crate::scene::ShapeDef`] or `null`, and `spokes`: the local
/// points (m) its joints and springs hold it by, drawn as bars from the
/// centre when it has no shape), `masses` (`{"name", "offset"}`), `beams`
/// (`{"name", "offset", "elements", "element_length", "direction"}`) and
/// `ground` (every ground point a joint or spring holds, m; a clamp's at
/// its node's initial position).
pub(super) fn geometry(scene: &Scene, model: &Model) -> Result<Value> {
    let mut joints = Vec::new();
    // Every held point, for the ground markers and the rigid spokes.
    let mut held: Vec<Point> = Vec::new();
    let mut ground: Vec<[f64; 2]> = Vec::new();
    for (j, def) in scene.joints.iter().enumerate() {
        let location = format!("joints[{j}]");
        let points = ends(model, &location, def)?;
        joints.push(joint(&location, def, &points, model)?);
        if let JointDef::Clamp { .. } = def {
            // Held where the node starts: the ground point it never leaves.
            ground.push(points[0].position(|i| model.q0[i]));
        }
        held.extend(points);
    }
    let mut springs = Vec::new();
    let mut rotational = Vec::new();
    for force in &model.forces {
        match force {
            Force::SpringDamper(s) => {
                springs.push(json!({
                    "name": format!("forces[{}]", s.index),
                    "a": point(&s.a),
                    "b": point(&s.b),
                }));
                held.extend([s.a, s.b]);
            }
            Force::RotationalSpringDamper(r) => rotational.push(json!({
                "name": format!("forces[{}]", r.index),
                "at": point(&Point::Rigid { dof: r.angle - 2, local: [0.0, 0.0] }),
            })),
        }
    }
    ground.extend(held.iter().filter_map(|p| match *p {
        Point::Ground(g) => Some(g),
        _ => None,
    }));
    let mut unique: Vec<[f64; 2]> = Vec::with_capacity(ground.len());
    for g in ground {
        if !unique.contains(&g) {
            unique.push(g);
        }
    }
    let ground = unique;
    // The points a rigid body given by its mass alone is drawn to (from its
    // centre): those its joints and springs hold, and those its loads and
    // sensors name (a bar's free end carrying only a sensor).
    let mut named = held.clone();
    named.extend(model.sensors.iter().filter_map(|s| match s.kind {
        SensorKind::Position(p) | SensorKind::Velocity(p) => Some(p),
        _ => None,
    }));
    named.extend(model.point_loads.iter().map(|l| l.point));
    let rigids: Vec<Value> = model
        .rigids
        .iter()
        .map(|r| {
            let shape = match scene.bodies.get(&r.name) {
                Some(BodyDef::Rigid { shape, .. }) => shape.clone(),
                _ => None,
            };
            let mut spokes: Vec<[f64; 2]> = Vec::new();
            for p in &named {
                if let Point::Rigid { dof, local } = *p {
                    if dof == r.offset && local != [0.0, 0.0] && !spokes.contains(&local) {
                        spokes.push(local);
                    }
                }
            }
            json!({ "name": r.name, "offset": r.offset, "shape": shape, "spokes": spokes })
        })
        .collect();
    let masses: Vec<Value> = model
        .point_masses
        .iter()
        .map(|m| json!({ "name": m.name, "offset": m.offset }))
        .collect();
    let beams: Vec<Value> = model
        .beams
        .iter()
        .map(|b| {
            json!({
                "name": b.name,
                "offset": b.offset,
                "elements": b.elements,
                "element_length": b.element.length,
                "direction": b.direction,
            })
        })
        .collect();
    Ok(json!({
        "joints": joints,
        "springs": springs,
        "rotational": rotational,
        "rigids": rigids,
        "masses": masses,
        "beams": beams,
        "ground": ground,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> (Scene, Model) {
        let path = format!("{}/examples/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
        let scene = Scene::from_file(&path).unwrap();
        let model = Model::from_scene(&scene).unwrap();
        (scene, model)
    }

    #[test]
    fn the_slider_cranks_joints_shapes_and_ground() {
        let (scene, model) = shipped("slider_crank.json");
        let g = geometry(&scene, &model).unwrap();
        let types: Vec<&str> = g["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j["type"].as_str().unwrap())
            .collect();
        assert_eq!(
            types,
            ["revolute", "driver", "revolute", "revolute", "prismatic"]
        );
        // The crank's pivot and the guide's point are one ground point.
        assert_eq!(g["ground"], json!([[0.0, 0.0]]));
        assert_eq!(g["joints"][4]["axis"], json!({ "g": [1.0, 0.0] }));
        assert_eq!(g["joints"][1]["coordinate"], "angle");
        // Rigid bodies keep their shapes; the rod's pin on the crank is a
        // beam node joined to a rigid-body point.
        let crank = &g["rigids"][0];
        assert_eq!(crank["name"], "crank");
        assert_eq!(crank["shape"], json!({ "cuboid": [0.075, 0.01] }));
        let rod = model.beams[0].offset;
        assert_eq!(g["joints"][2]["points"][0], json!({ "n": rod }));
        assert_eq!(
            g["joints"][2]["points"][1],
            json!({ "r": crank["offset"], "l": [0.075, 0.0] })
        );
        // The scene's points evaluate where the model puts them.
        let p = model.point(
            "test",
            &NodeRef {
                body: "crank".into(),
                point: Some([0.075, 0.0]),
                ..NodeRef::default()
            },
        );
        assert_eq!(p.unwrap().position(|i| model.q0[i]), [0.15, 0.0]);
    }

    #[test]
    fn a_bar_is_drawn_to_the_points_its_sensors_and_loads_name() {
        use crate::prelude::*;
        // A builder bar (mass and inertia only) pinned at its start, its
        // free end named only by a sensor, a load at 0.2 m.
        let mut b = SceneBuilder::new();
        let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [0.6, 0.0], 1.0).name("bar"));
        b.revolute(bar.start(), Ground.at([0.0, 0.0]));
        b.sensor("tip", bar.end())
            .point_load(bar.at(0.2), [0.0, -1.0]);
        let scene = b.build().unwrap();
        let model = Model::from_scene(&scene).unwrap();
        let g = geometry(&scene, &model).unwrap();
        let spokes = &g["rigids"][0]["spokes"];
        // Local points from the centre: the pin, the load, the tip.
        for p in [[-0.3, 0.0], [0.3, 0.0]] {
            assert!(spokes.as_array().unwrap().contains(&json!(p)), "{spokes}");
        }
        assert_eq!(spokes.as_array().unwrap().len(), 3, "{spokes}");
        // Sensors and loads draw no ground marker.
        assert_eq!(g["ground"], json!([[0.0, 0.0]]));
    }

    #[test]
    fn a_body_given_by_mass_alone_gets_bars_to_its_joints() {
        let (scene, model) = shipped("flexible_slider_crank.json");
        let g = geometry(&scene, &model).unwrap();
        let crank = &g["rigids"][0];
        assert_eq!(crank["shape"], Value::Null);
        assert_eq!(crank["spokes"], json!([[-0.075, 0.0], [0.075, 0.0]]));
        assert_eq!(g["masses"][0]["name"], "slider");
        assert_eq!(g["beams"][0]["elements"], 8);
    }
}
