//! Speed of the software renderer: one 320×240 frame of a world with the
//! dumbbell from each camera, and the PNG encoding of one.
//!
//! `cargo bench -p affordance-world --bench render`
#![allow(missing_docs)] // criterion_group! generates an undocumented function.

use affordance_world::{CameraView, ObjectKind, World, WorldConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn frames(c: &mut Criterion) {
    let world = World::new(WorldConfig::new(ObjectKind::Dumbbell).seed(3)).unwrap();
    let mut g = c.benchmark_group("render_320x240");
    for view in CameraView::ALL {
        g.bench_function(view.name(), |b| {
            b.iter(|| world.render(view, 320, 240).unwrap())
        });
    }
    let image = world.render(CameraView::Oblique, 320, 240).unwrap();
    g.bench_function("png_oblique", |b| b.iter(|| image.to_png().unwrap()));
    g.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
