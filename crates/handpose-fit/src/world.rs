//! The rapier world of the hand: 17 convex bodies joined by limited spherical impulse joints.
//!
//! Units: the world is simulated directly in **millimetres** (the model's unit) with
//! `length_unit = 100`, i.e. rapier's tolerances are scaled as for bodies about a tenth of a metre
//! across (a hand), which gives a 0.5 mm contact slop and 2 mm prediction distance. Masses are in
//! kg (density 1e-6 kg/mm³, water), forces in kg·mm/s². Poses cross the boundary as nalgebra
//! `Isometry3<f32>` and are converted to rapier's glam types only here.

use crate::Result;
use crate::convert::{iso, p, pose, v};
use handpose_model::Error as ModelError;
use handpose_model::{Bone, HandModel, HandPose};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::dynamics::{
    GenericJointBuilder, ImpulseJointHandle, ImpulseJointSet, IntegrationParameters, JointAxesMask,
    JointAxis, MotorModel, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d::geometry::{ColliderBuilder, Group, InteractionGroups, InteractionTestMode, Ray};
use rapier3d::math::{Pose, Vector};
use rapier3d::parry::query::{PointQuery, RayCast};
use rapier3d::parry::shape::{ConvexPolyhedron, Shape};
use rapier3d::pipeline::PhysicsWorld;

/// Number of bodies of the hand (forearm, palm, 15 finger bones).
pub const BODIES: usize = 17;

/// Density of the bodies, kg/mm³ (water); only mass ratios matter, the spring gains scale by mass.
const DENSITY: f32 = 1.0e-6;

/// One rigid body of the hand, in its own local frame.
#[derive(Clone, Debug)]
pub struct BodySpec {
    /// Vertices of the convex hull, local frame, mm.
    pub hull: Vec<Point3<f32>>,
}

/// A joint of the simulation between two bodies: both bodies' joint frames and the angular
/// limits (the model's own joint description is `handpose_model::JointSpec`).
#[derive(Clone, Debug)]
pub struct BodyJoint {
    /// Parent body index.
    pub parent: usize,
    /// Child body index.
    pub child: usize,
    /// The joint frame in the parent's local frame.
    pub frame_parent: Isometry3<f32>,
    /// The joint frame in the child's local frame.
    pub frame_child: Isometry3<f32>,
    /// Limits in radians about the joint frame's x, y, z axes, as `[min, max]`, measured as
    /// `2·atan2(q_axis, q_w)` of the child frame relative to the parent frame (rapier's measure).
    pub limits: [[f32; 2]; 3],
}

/// What the rapier world is built from: bodies, joints and the bodies that collide with nothing.
#[derive(Clone, Debug)]
pub struct HandSpec {
    /// The 17 bodies.
    pub bodies: Vec<BodySpec>,
    /// The joints (a tree over the bodies).
    pub joints: Vec<BodyJoint>,
    /// Bodies excluded from all self-collision (the thumb's metacarpal, as the reference tracker).
    pub no_collision: Vec<usize>,
    /// Poses of the bodies in the model's rest pose (world frame, mm): the pose the joints are
    /// defined against and the one the initialisation aligns.
    pub rest: Vec<Isometry3<f32>>,
}

/// Simulation settings of the hand world.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldParams {
    /// Time step, s.
    pub dt: f32,
    /// Rapier solver iterations per step.
    pub solver_iterations: usize,
    /// Linear damping of the bodies, 1/s.
    pub linear_damping: f32,
    /// Angular damping of the bodies, 1/s.
    pub angular_damping: f32,
    /// Collision shapes are the hulls shrunk about their centroid by this factor across the bone.
    pub collision_shrink_across: f32,
    /// ... and by this factor along the bone (its longest extent).
    pub collision_shrink_along: f32,
    /// Self-collision between non-neighbouring bodies.
    pub self_collision: bool,
}

impl HandSpec {
    /// The simulation's view of a `handpose-model` hand: its hulls, its joints (frames, anchors
    /// and per-axis limits), the thumb's metacarpal free of self-collision, and the rest pose.
    pub fn from_model(model: &HandModel) -> HandSpec {
        let rest = model.bone_poses(&HandPose::rest(Isometry3::identity()));
        HandSpec {
            bodies: model
                .bones
                .iter()
                .map(|b| BodySpec {
                    hull: b.hull.clone(),
                })
                .collect(),
            joints: model
                .joints
                .iter()
                .map(|j| BodyJoint {
                    parent: j.parent,
                    child: j.child,
                    frame_parent: Isometry3::from_parts(
                        Translation3::from(j.anchor_parent.coords),
                        j.frame,
                    ),
                    frame_child: Isometry3::from_parts(
                        Translation3::from(j.anchor_child.coords),
                        UnitQuaternion::identity(),
                    ),
                    limits: std::array::from_fn(|k| [j.limits.min[k], j.limits.max[k]]),
                })
                .collect(),
            no_collision: vec![Bone::ThumbMetacarpal.index()],
            rest: rest.to_vec(),
        }
    }
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            dt: 1.0 / 60.0,
            // 16 iterations (the reference tracker's sweeps) measured 31.6 against 33.4 mm with
            // the data inside the solver and the labels alone (before the final settings): not
            // worth 1.5x the fit's time.
            solver_iterations: 4,
            linear_damping: 20.0,
            angular_damping: 20.0,
            // The reference tracker's 0.7 × 0.7 × 0.9 so that fingers may touch.
            collision_shrink_across: 0.7,
            collision_shrink_along: 0.9,
            self_collision: true,
        }
    }
}

/// A body's pull towards the pose its data asks for, solved inside rapier's solver together
/// with the joints, their limits and the contacts: six motors (three linear axes at the body's
/// centroid, three angular) on a joint from a kinematic anchor placed at `target`. The motors
/// are force-based implicit springs, so a stiff pull on a light finger bone stays stable (an
/// explicit spring force must stay below `m/dt²`), and their bounded impulse lets the joints
/// win against noisy data, as the reference tracker's capped data constraints do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pull {
    /// Where the body should be (world frame).
    pub target: Isometry3<f32>,
    /// Force per mm of the centroid's offset from its target, kg/s².
    pub stiffness: f32,
    /// Torque per radian of the body's turn from its target, kg·mm²/s².
    pub angular_stiffness: f32,
    /// Damping of the pull as a fraction of critical (for the body alone).
    pub damping_ratio: f32,
    /// Largest force of each linear motor, kg·mm/s².
    pub max_force: f32,
    /// Largest torque of each angular motor, kg·mm²/s².
    pub max_torque: f32,
}

/// The linear and the angular axes, in rapier's order.
const LIN_AXES: [JointAxis; 3] = [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ];
const ANG_AXES: [JointAxis; 3] = [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ];

/// The hand as a rapier simulation.
pub struct HandWorld {
    world: PhysicsWorld,
    handles: Vec<RigidBodyHandle>,
    shapes: Vec<ConvexPolyhedron>,
    /// Local centroid of each hull and the radius of a sphere about it holding the hull.
    spheres: Vec<(Point3<f32>, f32)>,
    masses: Vec<f32>,
    /// Mean principal moment of inertia of each body about its centroid, kg·mm².
    inertia: Vec<f32>,
    /// Per body: the kinematic anchor of its data pull and the motor joint from it.
    anchors: Vec<(RigidBodyHandle, ImpulseJointHandle)>,
    /// Joint handles with the child body and the flexion (x) limits of each.
    joints: Vec<(rapier3d::dynamics::ImpulseJointHandle, usize, [f32; 2])>,
    dt: f32,
}

impl HandWorld {
    /// Builds the world; errors name the body whose hull is degenerate.
    pub fn new(spec: &HandSpec, params: &WorldParams) -> Result<Self> {
        for (what, found) in [
            ("bodies", spec.bodies.len()),
            ("rest poses", spec.rest.len()),
        ] {
            if found != BODIES {
                return Err(ModelError::Count {
                    what,
                    expected: BODIES,
                    found,
                }
                .into());
            }
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters = IntegrationParameters {
            dt: params.dt,
            length_unit: 100.0,
            num_solver_iterations: params.solver_iterations.max(1),
            ..IntegrationParameters::default()
        };

        // Pairs that must not collide: parent–child, siblings, grandparent–grandchild.
        let mut excluded = [0u32; BODIES];
        let mut parent_of = [usize::MAX; BODIES];
        for (joint, j) in spec.joints.iter().enumerate() {
            for (which, bone) in [("parent", j.parent), ("child", j.child)] {
                if bone >= BODIES {
                    return Err(ModelError::MissingBone { joint, which, bone }.into());
                }
            }
            parent_of[j.child] = j.parent;
        }
        for a in 0..BODIES {
            for b in 0..BODIES {
                let pa = parent_of[a];
                let pb = parent_of[b];
                let child_of = pa == b || pb == a;
                let siblings = pa != usize::MAX && pa == pb;
                let grand = (pa != usize::MAX && parent_of[pa] == b)
                    || (pb != usize::MAX && parent_of[pb] == a);
                if a == b || child_of || siblings || grand {
                    excluded[a] |= 1 << b;
                }
            }
        }
        for &n in &spec.no_collision {
            if n < BODIES {
                for (b, ex) in excluded.iter_mut().enumerate() {
                    *ex |= 1 << n;
                    if b == n {
                        *ex = u32::MAX;
                    }
                }
            }
        }

        let mut handles = Vec::with_capacity(BODIES);
        let mut shapes = Vec::with_capacity(BODIES);
        let mut spheres = Vec::with_capacity(BODIES);
        let mut masses = Vec::with_capacity(BODIES);
        let mut inertia = Vec::with_capacity(BODIES);
        for (i, body) in spec.bodies.iter().enumerate() {
            let pts: Vec<Vector> = body.hull.iter().map(v).collect();
            let finite = pts.iter().all(|q| q.is_finite());
            let shape = (finite && pts.len() >= 4)
                .then(|| ConvexPolyhedron::from_convex_hull(&pts))
                .flatten()
                .ok_or_else(|| degenerate(i, "no convex hull"))?;
            let mprops = shape.mass_properties(DENSITY);
            if mprops.mass().is_nan() || mprops.mass() <= 0.0 {
                return Err(degenerate(i, "the hull has no volume").into());
            }
            let c = p(mprops.local_com);
            let r = body
                .hull
                .iter()
                .map(|q| (q - c).norm())
                .fold(0.0f32, f32::max);
            // Shrink the collision hull about its centroid: less across the bone's long axis.
            let along = longest_axis(&body.hull);
            let shrunk: Vec<Vector> = body
                .hull
                .iter()
                .map(|q| {
                    let d = q - c;
                    let a = along * along.dot(&d);
                    let across = d - a;
                    v(&(c
                        + a * params.collision_shrink_along
                        + across * params.collision_shrink_across))
                })
                .collect();
            let groups = InteractionGroups::new(
                Group::from_bits_truncate(1 << i),
                Group::from_bits_truncate(if params.self_collision {
                    !excluded[i] & ((1 << BODIES) - 1)
                } else {
                    0
                }),
                InteractionTestMode::And,
            );
            let collider = ColliderBuilder::convex_hull(&shrunk)
                .ok_or_else(|| degenerate(i, "no collision hull"))?
                .density(0.0)
                .friction(0.0)
                .collision_groups(groups);
            let rb = RigidBodyBuilder::dynamic()
                .pose(pose(&spec.rest[i]))
                .additional_mass_properties(mprops)
                .linear_damping(params.linear_damping)
                .angular_damping(params.angular_damping)
                .can_sleep(false);
            let (h, _) = world.insert(rb, collider);
            handles.push(h);
            shapes.push(shape);
            spheres.push((c, r));
            masses.push(mprops.mass());
            let pi = mprops.principal_inertia();
            inertia.push((pi.x + pi.y + pi.z) / 3.0);
        }

        let mut joint_handles = Vec::with_capacity(spec.joints.len());
        for j in &spec.joints {
            let mut b = GenericJointBuilder::new(JointAxesMask::LOCKED_SPHERICAL_AXES)
                .local_frame1(pose(&j.frame_parent))
                .local_frame2(pose(&j.frame_child))
                .contacts_enabled(false);
            for (axis, lim) in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ]
                .into_iter()
                .zip(j.limits)
            {
                b = b.limits(axis, [lim[0].min(lim[1]), lim[0].max(lim[1])]);
            }
            let joints: &mut ImpulseJointSet = &mut world.impulse_joints;
            let h = joints.insert(handles[j.parent], handles[j.child], b.build(), true);
            joint_handles.push((h, j.child, j.limits[0]));
        }

        // The data pulls: an anchor per body (no collider) and a joint whose six motors start
        // switched off (no force).
        let mut anchors = Vec::with_capacity(BODIES);
        for (i, &h) in handles.iter().enumerate() {
            let a = world.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(pose(&spec.rest[i]))
                    .can_sleep(false),
            );
            let at = Pose::from_translation(v(&spheres[i].0));
            let mut b = GenericJointBuilder::new(JointAxesMask::empty())
                .local_frame1(at)
                .local_frame2(at)
                .contacts_enabled(false);
            for axis in LIN_AXES.into_iter().chain(ANG_AXES) {
                b = b
                    .motor_model(axis, MotorModel::ForceBased)
                    .motor_position(axis, 0.0, 0.0, 0.0)
                    .motor_max_force(axis, 0.0);
            }
            let jh = world.impulse_joints.insert(a, h, b.build(), true);
            anchors.push((a, jh));
        }

        Ok(HandWorld {
            world,
            handles,
            shapes,
            spheres,
            masses,
            inertia,
            anchors,
            joints: joint_handles,
            dt: params.dt,
        })
    }

    /// Time step, s.
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// Mass of each body, kg.
    pub fn masses(&self) -> &[f32] {
        &self.masses
    }

    /// Places every body (teleport) and clears velocities and forces; the data pulls' anchors
    /// go with them.
    pub fn set_bone_poses(&mut self, poses: &[Isometry3<f32>; BODIES]) {
        for ((h, q), (a, _)) in self.handles.iter().zip(poses).zip(&self.anchors) {
            self.world.bodies[*a].set_position(pose(q), false);
            let b = &mut self.world.bodies[*h];
            b.set_position(pose(q), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
            b.reset_forces(true);
            b.reset_torques(true);
        }
    }

    /// Sets every body's velocities to zero (keeps the poses).
    pub fn stop(&mut self) {
        for h in &self.handles {
            let b = &mut self.world.bodies[*h];
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
        }
    }

    /// World pose of body `i`.
    #[inline]
    pub fn bone_pose(&self, i: usize) -> Isometry3<f32> {
        iso(self.world.bodies[self.handles[i]].position())
    }

    /// World poses of all bodies.
    pub fn bone_poses(&self) -> [Isometry3<f32>; BODIES] {
        std::array::from_fn(|i| self.bone_pose(i))
    }

    /// World centre of mass of body `i`.
    #[inline]
    pub fn centroid(&self, i: usize) -> Point3<f32> {
        p(self.world.bodies[self.handles[i]].center_of_mass())
    }

    /// Local centroid of body `i`'s hull and the radius of a sphere about it holding the hull.
    #[inline]
    pub fn bounding_sphere(&self, i: usize) -> (Point3<f32>, f32) {
        self.spheres[i]
    }

    /// Closest point of body `i`'s surface to `q` (world frame), and whether `q` is inside.
    #[inline]
    pub fn project(&self, i: usize, q: &Point3<f32>) -> (Point3<f32>, bool) {
        let pos = self.world.bodies[self.handles[i]].position();
        let pr = self.shapes[i].project_point(pos, v(q), false);
        (p(pr.point), pr.is_inside)
    }

    /// Distance along the ray from the camera (origin) through `dir` (unit) to body `i`, if the
    /// ray meets it within `max_t`.
    #[inline]
    pub fn camera_ray(&self, i: usize, dir: &Vector3<f32>, max_t: f32) -> Option<f32> {
        let pos = self.world.bodies[self.handles[i]].position();
        let ray = Ray::new(Vector::ZERO, Vector::new(dir.x, dir.y, dir.z));
        self.shapes[i].cast_ray(pos, &ray, max_t, true)
    }

    /// Like [`HandWorld::camera_ray`], with the body's outward surface normal at the hit.
    #[inline]
    pub fn camera_ray_normal(
        &self,
        i: usize,
        dir: &Vector3<f32>,
        max_t: f32,
    ) -> Option<(f32, Vector3<f32>)> {
        let pos = self.world.bodies[self.handles[i]].position();
        let ray = Ray::new(Vector::ZERO, Vector::new(dir.x, dir.y, dir.z));
        self.shapes[i]
            .cast_ray_and_get_normal(pos, &ray, max_t, true)
            .map(|hit| {
                (
                    hit.time_of_impact,
                    Vector3::new(hit.normal.x, hit.normal.y, hit.normal.z),
                )
            })
    }

    /// Drives the flexion of the joint above body `child` towards `fraction` of its flexion
    /// range (a relaxed curl) with a soft motor, or releases it (`None`). For bodies the camera
    /// does not see: without data they would otherwise drift wherever momentum takes them.
    pub fn set_flex_prior(&mut self, child: usize, fraction: Option<f32>, stiffness: f32) {
        let Some(&(h, _, lim)) = self.joints.iter().find(|j| j.1 == child) else {
            return;
        };
        if let Some(joint) = self.world.impulse_joints.get_mut(h, false) {
            match fraction {
                Some(f) => {
                    let target = lim[0] + (lim[1] - lim[0]) * f.clamp(0.0, 1.0);
                    joint.data.set_motor_position(
                        JointAxis::AngX,
                        target,
                        stiffness,
                        2.0 * stiffness.sqrt(),
                    );
                }
                None => {
                    joint
                        .data
                        .set_motor_position(JointAxis::AngX, 0.0, 0.0, 0.0);
                }
            }
        }
    }

    /// Sets body `i`'s data pull for the next steps (`None` switches it off). The anchor is
    /// teleported (no velocity of its own), so the motors' damping acts on the body's velocity.
    pub fn set_pull(&mut self, i: usize, pull: Option<&Pull>) {
        let (a, jh) = self.anchors[i];
        if let Some(p) = pull {
            self.world.bodies[a].set_position(pose(&p.target), false);
        }
        let (m, inertia) = (self.masses[i], self.inertia[i]);
        let Some(joint) = self.world.impulse_joints.get_mut(jh, false) else {
            return;
        };
        let off = Pull {
            target: Isometry3::identity(),
            stiffness: 0.0,
            angular_stiffness: 0.0,
            damping_ratio: 0.0,
            max_force: 0.0,
            max_torque: 0.0,
        };
        let p = pull.unwrap_or(&off);
        let c_lin = 2.0 * p.damping_ratio * (p.stiffness * m).sqrt();
        let c_ang = 2.0 * p.damping_ratio * (p.angular_stiffness * inertia).sqrt();
        for axis in LIN_AXES {
            joint
                .data
                .set_motor(axis, 0.0, 0.0, p.stiffness, c_lin)
                .set_motor_max_force(axis, p.max_force);
        }
        for axis in ANG_AXES {
            joint
                .data
                .set_motor(axis, 0.0, 0.0, p.angular_stiffness, c_ang)
                .set_motor_max_force(axis, p.max_torque);
        }
    }

    /// Clears user forces and torques on every body (both: `reset_forces` keeps torques).
    pub fn clear_forces(&mut self) {
        for h in &self.handles {
            let b = &mut self.world.bodies[*h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
    }

    /// Adds a force and a torque (about the centre of mass) to body `i`, kept until cleared.
    #[inline]
    pub fn add_wrench(&mut self, i: usize, force: &Vector3<f32>, torque: &Vector3<f32>) {
        let b = &mut self.world.bodies[self.handles[i]];
        b.add_force(Vector::new(force.x, force.y, force.z), true);
        b.add_torque(Vector::new(torque.x, torque.y, torque.z), true);
    }

    /// Advances the simulation by one time step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// Number of contact pairs between bodies currently touching (for diagnostics and tests).
    pub fn touching_pairs(&self) -> usize {
        self.world
            .narrow_phase
            .contact_pairs()
            .filter(|c| c.has_any_active_contact())
            .count()
    }

    /// The body the collider belongs to, by index.
    fn body_index(&self, h: RigidBodyHandle) -> Option<usize> {
        self.handles.iter().position(|&x| x == h)
    }

    /// Deepest penetration (mm) between the *collision* shapes of bodies that may collide.
    pub fn max_penetration(&self) -> f32 {
        let mut worst = 0.0f32;
        for pair in self.world.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let (Some(b1), Some(b2)) = (c1.parent(), c2.parent()) else {
                continue;
            };
            if self.body_index(b1).is_none() || self.body_index(b2).is_none() {
                continue;
            }
            for m in pair.manifolds() {
                for pt in &m.points {
                    worst = worst.max(-pt.dist);
                }
            }
        }
        worst
    }
}

fn degenerate(bone: usize, reason: &str) -> ModelError {
    ModelError::DegenerateHull {
        bone,
        reason: reason.to_owned(),
    }
}

/// Unit vector of the hull's longest extent (largest eigenvector of the vertex scatter).
fn longest_axis(hull: &[Point3<f32>]) -> Vector3<f32> {
    let n = hull.len().max(1) as f32;
    let c = hull.iter().fold(Vector3::zeros(), |a, q| a + q.coords) / n;
    let mut m = nalgebra::Matrix3::<f32>::zeros();
    for q in hull {
        let d = q.coords - c;
        m += d * d.transpose();
    }
    let e = m.symmetric_eigen();
    let (k, _) = e
        .eigenvalues
        .iter()
        .enumerate()
        .fold((0, f32::MIN), |b, (i, &x)| if x > b.1 { (i, x) } else { b });
    e.eigenvectors.column(k).into_owned().normalize()
}
