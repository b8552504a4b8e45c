use super::body::{LinkGeometry, Scene};
use super::checker::{Checker, Part};
use super::mesh::MeshData;
use super::solid::{segment_distance, MeshMode};
use crate::math::Pose;
use crate::model::urdf::info::ArmInfo;
use crate::model::urdf::links::LinkShape;
use crate::model::urdf::shapes::Shape;
use crate::model::Chain;
use crate::watch::Shared;
use std::sync::Arc;

fn at(x: f64, y: f64, z: f64) -> Pose {
    let mut p = Pose::IDENTITY;
    p.translation = [x, y, z];
    p
}

/// A planar 3R arm along x (links of length 1), a capsule of radius `r` on each
/// link from its joint to the next.
fn planar(r: f64) -> (Arc<Chain>, ArmInfo) {
    planar_within(r, 4.0)
}

/// [`planar`] with joint limits `[-limit, limit]`.
pub(crate) fn planar_within(r: f64, limit: f64) -> (Arc<Chain>, ArmInfo) {
    use crate::{DhRow, JointKind};
    let rows = vec![DhRow::new(JointKind::Revolute, 0.0, 0.0, 1.0, 0.0); 3];
    let chain = Chain::new(
        rows,
        vec![-limit; 3],
        vec![limit; 3],
        crate::Convention::Standard,
    )
    .unwrap();
    let mut info = ArmInfo::default();
    for f in 1..=3 {
        let origin = Pose::from_xyz_rpy([-0.5, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        info.collisions.push(LinkShape {
            link: format!("link{f}"),
            frame: f,
            origin,
            shape: Shape::Capsule {
                radius: r,
                length: 1.0,
            },
            rgba: None,
            name: None,
        });
    }
    (Arc::new(chain), info)
}

fn checker(r: f64, scene: Scene) -> Checker {
    let (chain, info) = planar(r);
    let g = LinkGeometry::new(&info, 4, MeshMode::Hull, u64::MAX).unwrap();
    Checker::new(chain, Arc::new(g), Arc::new(scene), true, &[])
}

#[test]
fn segment_distances_match_formulas() {
    let d = segment_distance(
        &[0.0; 3],
        &[1.0, 0.0, 0.0],
        &[0.5, 1.0, 0.0],
        &[0.5, 2.0, 0.0],
    );
    assert!((d - 1.0).abs() < 1e-15);
    // skew lines: the common perpendicular
    let d = segment_distance(
        &[-1.0, 0.0, 0.0],
        &[1.0, 0.0, 0.0],
        &[0.0, -1.0, 2.0],
        &[0.0, 1.0, 2.0],
    );
    assert!((d - 2.0).abs() < 1e-15);
    // parallel, end to end
    let d = segment_distance(
        &[0.0; 3],
        &[1.0, 0.0, 0.0],
        &[3.0, 0.0, 0.0],
        &[4.0, 0.0, 0.0],
    );
    assert!((d - 2.0).abs() < 1e-15);
    // points
    let d = segment_distance(&[0.0; 3], &[0.0; 3], &[3.0, 4.0, 0.0], &[3.0, 4.0, 0.0]);
    assert!((d - 5.0).abs() < 1e-15);
}

#[test]
fn folded_arm_collides_with_itself_and_a_table() {
    let c = checker(0.1, Scene::default());
    let mut s = c.scratch();
    // links 1 and 3 only (adjacent pairs are never checked)
    assert_eq!(c.self_pairs(), &[(0, 2)]);
    assert!(!c.in_collision(&[0.0, 0.0, 0.0], &mut s).unwrap());
    // folded back twice: link 3 lies over link 1
    assert!(c.in_collision(&[0.0, 3.1, 3.1], &mut s).unwrap());
    let near = c.nearest_unchecked(&[0.0, 0.0, 0.0], &mut s);
    assert!((near.distance - (1.0 - 0.2)).abs() < 1e-12, "{near:?}");
    let mut scene = Scene::default();
    scene.add_halfspace([0.0, 0.0, 1.0], -0.15).unwrap();
    scene
        .add_primitive(
            &Shape::Box {
                size: [0.2, 0.2, 0.2],
            },
            at(2.5, 0.0, 0.0),
        )
        .unwrap();
    let c = checker(0.1, scene);
    let mut s = c.scratch();
    // the last link reaches x = 3, through the box
    assert!(c.in_collision(&[0.0; 3], &mut s).unwrap());
    let near = c.nearest_unchecked(&[0.0; 3], &mut s);
    assert_eq!(near.pair, Some((Part::Link(2), Part::Obstacle(1))));
    // folded up out of the box: the table is 0.05 below the capsules
    let near = c.nearest_unchecked(&[1.5, 0.0, 0.0], &mut s);
    assert!((near.distance - 0.05).abs() < 1e-12, "{near:?}");
}

#[test]
fn batches_equal_single_calls() {
    let mut scene = Scene::default();
    scene
        .add_primitive(&Shape::Sphere { radius: 0.3 }, at(1.5, 1.0, 0.0))
        .unwrap();
    let c = checker(0.1, scene);
    let mut rng = crate::math::SplitMix64(7);
    let qs: Vec<f64> = (0..3000).map(|_| rng.next_f64() * 8.0 - 4.0).collect();
    let mut yes = vec![false; 1000];
    let mut near = vec![
        super::Nearest {
            distance: 0.0,
            pair: None
        };
        1000
    ];
    c.in_collision_batch(&qs, &mut yes, &Shared::default())
        .unwrap();
    c.nearest_batch(&qs, &mut near, &Shared::default()).unwrap();
    let mut s = c.scratch();
    for (k, q) in qs.chunks(3).enumerate() {
        assert_eq!(yes[k], c.in_collision_unchecked(q, &mut s));
        let one = c.nearest_unchecked(q, &mut s);
        assert_eq!(near[k].distance.to_bits(), one.distance.to_bits());
        // the yes/no and the distance agree away from contact
        if one.distance.abs() > 1e-9 {
            assert_eq!(yes[k], one.distance < 0.0, "{q:?} {one:?}");
        }
    }
    assert!(yes.iter().any(|&y| y) && yes.iter().any(|&y| !y));
}

#[test]
fn bad_geometry_is_a_clear_error() {
    let mut scene = Scene::default();
    let e = scene.add_halfspace([0.0; 3], 1.0).unwrap_err().to_string();
    assert!(e.contains("normal"), "{e}");
    let e = scene
        .add_points(vec![[0.0, f64::NAN, 0.0]], 0.1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 0"), "{e}");
    let flat = MeshData {
        vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        faces: vec![[0, 1, 2]],
    };
    let e = scene
        .add_mesh(Some(flat), None, Pose::IDENTITY, MeshMode::Hull, u64::MAX)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no triangle with an area"), "{e}");
    let square = MeshData {
        vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    };
    let e = scene
        .add_mesh(Some(square), None, Pose::IDENTITY, MeshMode::Hull, u64::MAX)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no volume"), "{e}");
    let (_, mut info) = planar(0.1);
    info.collisions[1].shape = Shape::Mesh {
        filename: "/nonexistent/link2.stl".into(),
        scale: [1.0; 3],
    };
    let e = LinkGeometry::new(&info, 4, MeshMode::Hull, u64::MAX)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link2") && e.contains("/nonexistent/link2.stl"),
        "{e}"
    );
}

#[test]
fn zero_size_box_is_refused_and_a_point_is_a_zero_sphere() {
    let mut scene = Scene::default();
    let e = scene
        .add_primitive(
            &Shape::Box {
                size: [0.1, 0.0, 0.1],
            },
            Pose::IDENTITY,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("size[1]") && e.contains("needs a volume"), "{e}");
    scene
        .add_primitive(&Shape::Sphere { radius: 0.0 }, at(0.5, 0.05, 0.0))
        .unwrap();
    let c = checker(0.1, scene);
    let mut s = c.scratch();
    assert!(c.in_collision(&[0.0; 3], &mut s).unwrap());
    let n = c.nearest_unchecked(&[0.0; 3], &mut s);
    assert!((n.distance + 0.05).abs() < 1e-12, "{n:?}");
}

#[test]
fn mesh_memory_is_checked_from_the_header() {
    let dir = std::env::temp_dir().join(format!("arm5dof-collide-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("huge.stl");
    // a binary STL of 4 million triangles (200 MB): refused before reading
    let mut bytes = vec![0u8; 80];
    bytes.extend_from_slice(&4_000_000u32.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    // sparse: no 200 MB written
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len(84 + 50 * 4_000_000).unwrap();
    drop(f);
    let e = super::mesh::read_mesh(&path, [1.0; 3], "collisions[0]", 1 << 30)
        .unwrap_err()
        .to_string();
    assert!(e.contains("memory budget") && e.contains("huge.stl"), "{e}");
    std::fs::write(&path, &bytes).unwrap();
    // a header that announces more than the file holds
    let e = super::mesh::estimate_bytes(&path, "collisions[0]")
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated") && e.contains("huge.stl"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The IK solvers accept only collision-free solutions ([`IkOptions::collision`]):
/// a start that solves the target inside a ball is not the answer, the restarts
/// find one clear of it; a ball around the target leaves only colliding
/// solutions, reported as such with the configuration that reaches the target.
#[test]
fn ik_accepts_only_collision_free_solutions() {
    use crate::ik::{IkOptions, Reason, Target};
    let (chain, info) = planar(0.05);
    let g = Arc::new(LinkGeometry::new(&info, 4, MeshMode::Hull, u64::MAX).unwrap());
    let q = [0.3, 0.9, -0.6];
    let target = Target::Position(chain.position(&q).unwrap());
    let frames = chain.fk_frames(&q).unwrap();
    let elbow = frames[2].translation;
    let check = |scene: Scene| {
        let c = Checker::new(
            Arc::clone(&chain),
            Arc::clone(&g),
            Arc::new(scene),
            true,
            &[],
        );
        IkOptions {
            collision: Some(Arc::new(c)),
            ..IkOptions::default()
        }
    };
    let plain = chain.ik(&target, Some(&q), &IkOptions::default()).unwrap();
    assert!(plain.1.success && plain.1.restarts == 0 && plain.0 == q);
    let mut ball = Scene::default();
    let sphere = Shape::Sphere { radius: 0.1 };
    ball.add_primitive(&sphere, at(elbow[0], elbow[1], elbow[2]))
        .unwrap();
    let opts = check(ball);
    let c = opts.collision.as_ref().unwrap();
    assert!(c.in_collision(&q, &mut c.scratch()).unwrap());
    let (x, rep) = chain.ik(&target, Some(&q), &opts).unwrap();
    assert!(rep.success && rep.restarts >= 1, "{rep:?}");
    assert!(!c.in_collision(&x, &mut c.scratch()).unwrap());
    let p = target.position();
    let mut around = Scene::default();
    around.add_primitive(&sphere, at(p[0], p[1], p[2])).unwrap();
    let opts = check(around);
    let (x, rep) = chain.ik(&target, Some(&q), &opts).unwrap();
    assert_eq!(rep.reason, Reason::InCollision);
    assert!(!rep.success && rep.position_error <= 1e-9);
    let c = opts.collision.as_ref().unwrap();
    assert!(c.in_collision(&x, &mut c.scratch()).unwrap());
}

/// The closed-form segment–box distance equals the least distance over a fine
/// sampling of the segment (to the sampling's resolution, never above it), and
/// the capsule–box yes/no built on it equals parry's GJK away from contact.
#[test]
fn segment_box_distance_matches_sampling_and_parry() {
    use super::solid::{segment_box_distance, Placed, Solid};
    use parry3d_f64::shape::SharedShape;
    let mut rng = crate::math::SplitMix64(11);
    let mut u = |a: f64, b: f64| a + (b - a) * rng.next_f64();
    let point_box = |x: &[f64; 3], h: &[f64; 3]| {
        (0..3)
            .map(|i| (x[i].abs() - h[i]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let mut agree = 0;
    for k in 0..400 {
        let h = [u(0.1, 1.0), u(0.1, 1.0), u(0.1, 1.0)];
        let p = [u(-2.0, 2.0), u(-2.0, 2.0), u(-2.0, 2.0)];
        // every tenth a point (a sphere's segment)
        let q = if k % 10 == 0 {
            p
        } else {
            [u(-2.0, 2.0), u(-2.0, 2.0), u(-2.0, 2.0)]
        };
        let d = segment_box_distance(&p, &q, &h);
        let steps = 20_000;
        let sampled = (0..=steps)
            .map(|j| {
                let t = j as f64 / steps as f64;
                let x = [
                    p[0] + t * (q[0] - p[0]),
                    p[1] + t * (q[1] - p[1]),
                    p[2] + t * (q[2] - p[2]),
                ];
                point_box(&x, &h)
            })
            .fold(f64::INFINITY, f64::min);
        let len = segment_distance(&p, &p, &q, &q);
        assert!(d <= sampled + 1e-12, "{d} > {sampled}");
        assert!(
            d >= sampled - len / steps as f64 - 1e-12,
            "{d} << {sampled}"
        );
        // the yes/no against parry's, a capsule of radius r about the segment
        let r = u(0.0, 0.5);
        let mid = [
            (p[0] + q[0]) / 2.0,
            (p[1] + q[1]) / 2.0,
            (p[2] + q[2]) / 2.0,
        ];
        let axis = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        if len < 1e-9 || (d - r).abs() < 1e-9 {
            continue;
        }
        let z = [axis[0] / len, axis[1] / len, axis[2] / len];
        let e = if z[0].abs() < 0.6 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let c = crate::math::cross(&z, &e);
        let n = crate::math::dot(&c, &c).sqrt();
        let x = [c[0] / n, c[1] / n, c[2] / n];
        let y = crate::math::cross(&z, &x);
        let pose = Pose {
            x,
            y,
            z,
            translation: mid,
        };
        let cap = Placed::new(Solid::Capsule {
            half: len / 2.0,
            radius: r,
        });
        let bx = Placed::new(Solid::Shape(SharedShape::cuboid(h[0], h[1], h[2])));
        let ours = super::solid::intersects(&cap, &pose, &bx, &Pose::IDENTITY);
        let theirs = parry3d_f64::query::intersection_test(
            &super::solid::to_parry(&pose),
            &parry3d_f64::shape::Capsule::new_z(len / 2.0, r),
            &super::solid::to_parry(&Pose::IDENTITY),
            &parry3d_f64::shape::Cuboid::new(parry3d_f64::math::Vector::new(h[0], h[1], h[2])),
        )
        .unwrap()
        .intersecting;
        assert_eq!(ours, theirs, "segment {p:?} {q:?}, box {h:?}, r {r}");
        assert_eq!(ours, d <= r);
        agree += 1;
    }
    assert!(agree > 300);
}
