//! Pictures of a damage review: the scene coloured by grade, and headless close-ups of the
//! damaged objects for the HTML report.
//!
//! Grades are shown through the renderer's class colour mode: a copy of the cloud (or of
//! the object surfaces as a mesh) whose class of each object's points is its grade's code
//! in [`grade_palette`], 0 (grey) elsewhere. A close-up looks at the object's bounding box
//! from above and outside the wall (away from the nearest object of the other row).

use glam::{DVec3, Vec3};
use image::RgbaImage;
use nalgebra::Vector3;

use super::{
    ColorMode, GpuContext, MeshShading, PointSize, RenderError, Renderer, SceneRenderData,
    ViewCamera, ViewOptions, render_to_image,
};
use crate::algo::damage::grades::{Grade, UNGRADED_COLOR};
use crate::algo::damage::{DamageReport, ObjectGeometry, ObjectStatus, ObjectSurface};
use crate::export::damage_report::ReportViews;
use crate::model::{LabelClass, LabelSet, Mesh, PointCloud};

/// Close-up size, pixels.
pub const CLOSEUP_SIZE: [u32; 2] = [480, 360];

/// What a damage picture draws around the objects.
#[derive(Clone, Copy, Debug, Default)]
pub struct DamageGeometry<'a> {
    /// The labelled cloud the objects came from, if any.
    pub cloud: Option<&'a PointCloud>,
    /// The scene's mesh, if any (drawn when the objects are mesh surfaces).
    pub mesh: Option<&'a Mesh>,
}

/// The class code a grade is drawn with (0 = not an object; 5 = ungraded).
pub fn grade_code(grade: Option<Grade>) -> u16 {
    match grade {
        Some(g) => 1 + Grade::ALL.iter().position(|&x| x == g).unwrap_or(0) as u16,
        None => 5,
    }
}

/// The palette of [`grade_code`]s.
pub fn grade_palette() -> LabelSet {
    let class = |id: u16, name: &str, color: [u8; 3]| LabelClass {
        id,
        name: name.to_owned(),
        color,
        asprs_code: 1,
        is_object: false,
    };
    let mut classes = vec![class(0, "other", [120, 120, 120])];
    for (i, g) in Grade::ALL.iter().enumerate() {
        classes.push(class(1 + i as u16, g.as_str(), g.color()));
    }
    classes.push(class(5, "ungraded", UNGRADED_COLOR));
    LabelSet { classes }
}

/// Point classes recoloured by grade, from each point's instance id: each point of a present
/// object gets its row's [`grade_code`], every other point 0.
pub fn grade_classes(instances: &[u32], report: &DamageReport) -> Vec<u16> {
    let code_of: std::collections::HashMap<u32, u16> = report
        .rows
        .iter()
        .filter(|r| r.status == ObjectStatus::Present)
        .map(|r| (r.object_id, grade_code(r.grade)))
        .collect();
    instances
        .iter()
        .map(|id| code_of.get(id).copied().unwrap_or(0))
        .collect()
}

/// The report's close-ups rendered on a headless adapter, or why there are none (no
/// adapter on this machine).
pub fn report_closeups(
    geometry: &DamageGeometry<'_>,
    report: &DamageReport,
    objects: &[ObjectGeometry],
) -> ReportViews {
    let rendered = GpuContext::headless()
        .and_then(|ctx| render_damage_closeups(&ctx, geometry, report, objects));
    match rendered {
        Ok(images) => ReportViews::Rendered(images),
        Err(e) => ReportViews::Unavailable(e.to_string()),
    }
}

/// One close-up per damaged (moderate or severe) object, in table order.
pub fn render_damage_closeups(
    ctx: &GpuContext,
    geometry: &DamageGeometry<'_>,
    report: &DamageReport,
    objects: &[ObjectGeometry],
) -> Result<Vec<(u32, RgbaImage)>, RenderError> {
    let damaged: Vec<&ObjectGeometry> = report
        .rows
        .iter()
        .filter(|r| matches!(r.grade, Some(Grade::Moderate | Grade::Severe)))
        .filter_map(|r| objects.iter().find(|o| o.id == r.object_id))
        .collect();
    if damaged.is_empty() {
        return Ok(Vec::new());
    }
    let point_objects = objects
        .iter()
        .all(|o| matches!(o.surface, ObjectSurface::Points(_)));
    let (cloud, mesh) = match (geometry.cloud, point_objects) {
        (Some(cloud), true) => {
            let mut graded = cloud.clone();
            graded.labels.class = grade_classes(&cloud.labels.instance, report);
            (Some(graded), None)
        }
        _ => (
            None,
            Some(surfaces_by_grade(objects, report, geometry.mesh)),
        ),
    };
    let palette = grade_palette();
    let origin = cloud
        .as_ref()
        .map(|c| c.origin)
        .or_else(|| mesh.as_ref().map(|m| m.origin))
        .unwrap_or_else(Vector3::zeros);
    let data = SceneRenderData {
        cloud: cloud.as_ref(),
        mesh: mesh.as_ref(),
        cameras: Vec::new(),
        palette: &palette,
        origin: DVec3::new(origin.x, origin.y, origin.z),
    };
    let mut renderer = Renderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm);
    renderer.set_scene(&ctx.device, &ctx.queue, &data);
    let options = ViewOptions {
        color_mode: ColorMode::Class,
        point_size: PointSize::Pixels(4.0),
        mesh_shading: MeshShading::Lit,
        show_frusta: false,
        edl: true,
        background: [250, 250, 250],
        ..ViewOptions::default()
    };
    let up = Vector3::from(report.up);
    damaged
        .iter()
        .map(|object| {
            let camera = closeup_camera(object, report, &up, &origin);
            render_to_image(ctx, &mut renderer, &camera, &options, CLOSEUP_SIZE)
                .map(|image| (object.id, image))
        })
        .collect()
}

/// The object surfaces as one mesh, triangles classed by grade, over the rest of the
/// scene's mesh in grey (point objects become no triangles: they need the cloud).
fn surfaces_by_grade(
    objects: &[ObjectGeometry],
    report: &DamageReport,
    scene: Option<&Mesh>,
) -> Mesh {
    let origin = scene.map_or_else(Vector3::zeros, |m| m.origin);
    let mut mesh = Mesh {
        origin,
        ..Mesh::default()
    };
    if let Some(scene) = scene {
        // The objects' triangles are copies of scene triangles: drawn twice they would
        // z-fight, so the scene keeps only the triangles no object owns.
        let key = |p: &Vector3<f64>| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let owned: std::collections::HashSet<[u64; 3]> = objects
            .iter()
            .filter(|o| matches!(o.surface, ObjectSurface::Mesh { .. }))
            .flat_map(|o| o.positions().iter().map(key))
            .collect();
        mesh.positions.clone_from(&scene.positions);
        for t in 0..scene.triangles.len() {
            let corners = scene.triangle_world(t);
            if !corners.iter().all(|c| owned.contains(&key(c))) {
                mesh.triangles.push(scene.triangles[t]);
                mesh.triangle_class.push(0);
            }
        }
    }
    for object in objects {
        let ObjectSurface::Mesh {
            positions,
            triangles,
        } = &object.surface
        else {
            continue;
        };
        let code = report
            .rows
            .iter()
            .find(|r| r.object_id == object.id)
            .map_or(0, |r| grade_code(r.grade));
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(positions.iter().map(|p| {
            let l = p - origin;
            [l.x as f32, l.y as f32, l.z as f32]
        }));
        mesh.triangles
            .extend(triangles.iter().map(|t| t.map(|v| v + base)));
        mesh.triangle_class
            .extend(std::iter::repeat_n(code, triangles.len()));
    }
    mesh
}

/// A camera above and outside the wall looking at `object`'s bounding box: away from its
/// partner across the wall, else from the nearest object of the other side, else from the
/// nearest object.
fn closeup_camera(
    object: &ObjectGeometry,
    report: &DamageReport,
    up: &Vector3<f64>,
    origin: &Vector3<f64>,
) -> ViewCamera {
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for p in object.positions() {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let centre = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).norm()).max(1e-6);
    let horizontal = |v: Vector3<f64>| v - up * v.dot(up);
    let row = report.rows.iter().find(|r| r.object_id == object.id);
    let partner = row
        .and_then(|r| r.paired_with)
        .and_then(|id| report.rows.iter().find(|r| r.object_id == id));
    let nearest = |across: bool| {
        report
            .rows
            .iter()
            .filter(|r| r.object_id != object.id)
            .filter(|r| !across || (r.side.is_some() && r.side != row.and_then(|x| x.side)))
            .min_by(|a, b| {
                let d = |r: &&crate::algo::damage::DamageRow| {
                    horizontal(Vector3::from(r.centroid) - centre).norm()
                };
                d(a).total_cmp(&d(b))
            })
    };
    let outward = partner
        .or_else(|| nearest(true))
        .or_else(|| nearest(false))
        .and_then(|r| horizontal(centre - Vector3::from(r.centroid)).try_normalize(1e-9))
        .or_else(|| horizontal(Vector3::x()).try_normalize(1e-9))
        .unwrap_or_else(Vector3::y);
    let eye = centre + (outward * 2.2 + up * 1.6) * radius * 1.6;
    let local = |p: Vector3<f64>| {
        let l = p - origin;
        Vec3::new(l.x as f32, l.y as f32, l.z as f32)
    };
    let distance = (eye - centre).norm() as f32;
    ViewCamera {
        eye: local(eye),
        target: local(centre),
        up: Vec3::new(up.x as f32, up.y as f32, up.z as f32),
        fov_y_rad: 40f32.to_radians(),
        near: (0.01 * distance).max(1e-4),
        far: distance * 20.0,
        window: None,
    }
}
