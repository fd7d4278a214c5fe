//! Rendering a known state and checking pixels against geometry derived by hand from
//! Gymnasium's `render()` (CartPole: 600 x 400 screen, 125 px per metre, cart 50 x 30 px with
//! its centre 100 px above the bottom, pole 10 x 125 px hinged 7.5 px above the cart centre),
//! and against a frame Gymnasium itself drew (`tests/fixtures/make_render_fixtures.py`).
//!
//! Every check runs on both rasterizers: the CPU one (tiny-skia) always, the wgpu one where it
//! finds an adapter. Without one the wgpu half says so and is left out, unless
//! MAGNETS_REQUIRE_RENDER=1 (CI sets it: llvmpipe is there), where it fails.

use magnets::envs;
use magnets::render::cpu::CpuRenderer;
use magnets::render::frame::{Rasterizer, RenderError, RgbaImage};
use magnets::render::gpu::Renderer;

/// The rasterizers of 600 x 400 frames to hold to the same pictures.
fn renderers() -> Vec<Box<dyn Rasterizer>> {
    let mut all: Vec<Box<dyn Rasterizer>> = vec![Box::new(CpuRenderer::new(600, 400).unwrap())];
    match Renderer::new(600, 400) {
        Ok(r) => all.push(Box::new(r)),
        Err(e @ RenderError::NoAdapter(_)) if std::env::var("MAGNETS_REQUIRE_RENDER").as_deref() != Ok("1") => {
            eprintln!("the wgpu half of the render tests skipped: {e}");
        }
        Err(e) => panic!("{e}"),
    }
    all
}

fn close(px: [u8; 4], want: [u8; 3], tol: u8) -> bool {
    px[..3].iter().zip(want).all(|(a, b)| a.abs_diff(b) <= tol)
}

fn at(img: &RgbaImage, x: f32, y: f32) -> [u8; 4] {
    img.pixel(x.round() as u32, y.round() as u32)
}

const POLE: [u8; 3] = [202, 152, 101];
const AXLE: [u8; 3] = [129, 132, 203];
const WHITE: [u8; 3] = [255, 255, 255];
const BLACK: [u8; 3] = [0, 0, 0];

fn cartpole_frame(r: &mut dyn Rasterizer, x: f64, theta: f64) -> RgbaImage {
    let mut env = envs::make("cartpole").unwrap();
    env.reset(Some(0));
    let mut obs = vec![0.0; 4];
    env.set_state_into(&[x, 0.0, theta, 0.0], &mut obs).unwrap();
    r.render(&env.scene()).unwrap()
}

#[test]
fn cartpole_pixels_match_gymnasium_geometry() {
    for mut r in renderers() {
        let r = r.as_mut();
        let who = r.name();
        for (x, theta) in [(0.5, 0.2), (-1.2, -0.15), (0.0, 0.0)] {
            let img = cartpole_frame(r, x, theta);
            // pygame puts integer screen coordinates at pixel centres, and flips y: screen (x, y)
            // is image (x + 0.5, 399.5 - y)
            let cart_x = 300.0 + 125.0 * x as f32 + 0.5;
            let (pivot_x, pivot_y) = (cart_x, 399.5 - 107.5);
            // along the pole's axis, from just above the axle to just below its tip
            let (s, c) = (theta as f32).sin_cos();
            for d in (12..=112).step_by(4) {
                let d = d as f32;
                let p = at(&img, pivot_x + d * s, pivot_y - d * c);
                assert!(close(p, POLE, 3), "{who}: x={x} theta={theta}: pole pixel at distance {d} is {p:?}");
            }
            // beyond the tip (125 px less half the width) and beside the pole: background
            let (u, n) = ([s, -c], [c, s]);
            for (along, across) in [(132.0, 0.0), (60.0, -20.0), (60.0, 20.0)] {
                let (dx, dy) = (along * u[0] + across * n[0], along * u[1] + across * n[1]);
                let p = at(&img, pivot_x + dx, pivot_y + dy);
                assert!(
                    close(p, WHITE, 3),
                    "{who}: x={x} theta={theta}: background near the pole at {dx},{dy} is {p:?}"
                );
            }
            assert!(close(at(&img, pivot_x, pivot_y), AXLE, 3), "{who}: axle at the pivot");
            // the cart: 25 px either side of its centre, rows 285..315 from the top
            for dx in [-22.0, -15.0, 15.0, 22.0] {
                let p = at(&img, cart_x + dx, 310.0);
                assert!(close(p, BLACK, 3), "{who}: x={x}: cart pixel at {dx} is {p:?}");
            }
            for dx in [-29.0, 29.0] {
                let p = at(&img, cart_x + dx, 310.0);
                assert!(close(p, WHITE, 3), "{who}: x={x}: beside the cart at {dx} is {p:?}");
            }
            // background far away from everything (the overlay is off: no text in a bare scene)
            for (px, py) in [(40.0, 40.0), (560.0, 40.0), (40.0, 380.0), (560.0, 380.0)] {
                assert!(close(at(&img, px, py), WHITE, 0), "{who}: corner {px},{py}");
            }
        }
    }
}

/// Gymnasium's own frame of the same state, drawn by pygame: the same picture up to the
/// anti-aliased edges.
#[test]
fn cartpole_frame_matches_gymnasiums() {
    for mut r in renderers() {
        let r = r.as_mut();
        let who = r.name();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_render_CartPole-v1.json");
        let fx: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let state: Vec<f64> = serde_json::from_value(fx["state"].clone()).unwrap();
        let (w, h) = (fx["width"].as_u64().unwrap() as u32, fx["height"].as_u64().unwrap() as u32);
        let theirs = png_rgb(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_render_CartPole-v1.png"));
        assert_eq!(theirs.len(), (3 * w * h) as usize);
        let img = cartpole_frame(r, state[0], state[2]);
        let mut differ = 0;
        for y in 0..h {
            for x in 0..w {
                let p = img.pixel(x, y);
                let i = 3 * (y * w + x) as usize;
                if (0..3).any(|k| p[k].abs_diff(theirs[i + k]) > 48) {
                    differ += 1;
                }
            }
        }
        let share = differ as f64 / (w * h) as f64;
        eprintln!(
            "{who}: pixels differing from Gymnasium's frame by more than 48 in a channel: {differ} ({:.3}%)",
            100.0 * share
        );
        assert!(share < 0.003, "{who}: {differ} pixels differ");
    }
}

fn png_rgb(path: &str) -> Vec<u8> {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    buf
}

/// LunarLander after a reset: the hull's colour at its centre, black sky above the terrain,
/// the white moon below it, the yellow flags beside the helipad — positions from Gymnasium's
/// drawing (30 px per metre, pygame's pixel centres, y flipped) and the env's own state.
#[test]
fn lunar_lander_pixels_match_gymnasium_geometry() {
    for mut r in renderers() {
        let r = r.as_mut();
        let who = r.name();
        let mut env = envs::make("lunarlander").unwrap();
        env.reset(Some(3));
        let s = env.state();
        let img = r.render(&env.scene()).unwrap();
        let px = |x: f64, y: f64| at(&img, (x * 30.0 + 0.5) as f32, (399.5 - y * 30.0) as f32);
        let (hx, hy, angle) = (s[0], s[1], s[2]);
        // a point 5 px above the hull's origin, inside the hull polygon whatever its small tilt
        let (dx, dy) = (-(5.0 / 30.0) * angle.sin(), (5.0 / 30.0) * angle.cos());
        assert!(close(px(hx + dx, hy + dy), [128, 102, 230], 3), "{who}: hull colour, got {:?}", px(hx + dx, hy + dy));
        // terrain: chunk borders every 2 m at the smoothed heights (state entries 18..29)
        let heights = &s[18..29];
        for i in [1usize, 3, 7, 9] {
            let (x, h) = (2.0 * i as f64, heights[i]);
            assert!(close(px(x + 0.05, h + 0.6), BLACK, 3), "{who}: sky above chunk {i}");
            assert!(close(px(x + 0.05, h - 0.6), WHITE, 3), "{who}: moon below chunk {i}");
        }
        // the flags: yellow triangles 40..50 px above the helipad at x = 8 m and x = 12 m
        for fx in [8.0, 12.0] {
            let p = px(fx + 5.0 / 30.0, heights[5] + 45.0 / 30.0);
            assert!(close(p, [204, 204, 0], 3), "{who}: flag at {fx} m, got {p:?}");
        }
    }
}

/// BipedalWalker after a reset: the view scrolled so the hull sits a fifth into it, the hull's
/// colour at its origin, sky above the start pad, grass below it, the start flag's red —
/// positions from Gymnasium's drawing (30 px per metre, scroll = hull x − 4 m) and the env's state.
#[test]
fn bipedal_walker_pixels_match_gymnasium_geometry() {
    for mut r in renderers() {
        let r = r.as_mut();
        let who = r.name();
        let mut env = envs::make("bipedalwalker").unwrap();
        env.reset(Some(2));
        let s = env.state();
        let img = r.render(&env.scene()).unwrap();
        let scroll = s[0] - 600.0 / 30.0 / 5.0;
        let px = |x: f64, y: f64| at(&img, ((x - scroll) * 30.0 + 0.5) as f32, (399.5 - y * 30.0) as f32);
        let (hx, hy, angle) = (s[0], s[1], s[2]);
        // 3 px above the hull's origin, inside its polygon (it spans −8..+9 px about the origin)
        let (dx, dy) = (-(3.0 / 30.0) * angle.sin(), (3.0 / 30.0) * angle.cos());
        assert!(close(px(hx + dx, hy + dy), [127, 51, 229], 3), "{who}: hull colour, got {:?}", px(hx + dx, hy + dy));
        // the start pad is flat at 400 / 30 / 4 m: sky 0.3 m above it, grass 0.3 m below (left of the legs)
        let pad = 400.0 / 30.0 / 4.0;
        assert!(close(px(1.5, pad + 0.3), [215, 215, 255], 3), "{who}: sky, got {:?}", px(1.5, pad + 0.3));
        assert!(close(px(1.5, pad - 0.3), [102, 153, 76], 3), "{who}: grass, got {:?}", px(1.5, pad - 0.3));
        // the flag: a red triangle 40..50 px above the pad at x = 3 terrain steps
        let (fx, fy) = (3.0 * 14.0 / 30.0 + 6.0 / 30.0, pad + 45.0 / 30.0);
        assert!(close(px(fx, fy), [230, 51, 0], 3), "{who}: flag, got {:?}", px(fx, fy));
    }
}

/// Both rasterizers paint the same frame, the overlay's text included. They differ on
/// anti-aliased edges: egui blends in linear light on its sRGB target, tiny-skia (like pygame)
/// in sRGB, so a pixel half covered by black on white is 187 grey in wgpu and 128 on the CPU,
/// and a 1 px line between two pixel rows 162 / 209 against 92 / 163. So a pixel differing by
/// more than 48 in a channel counts only where one of the frames is flat around it (its 3 x 3
/// neighbourhood within 16 of it): at most 0.05 % of the frame may (a shape missing, moved or
/// recoloured, or text at another size, is thousands). Without an adapter the CPU frame's
/// overlay is checked alone: its box holds dark glyph pixels.
#[test]
fn the_cpu_and_wgpu_rasterizers_paint_the_same_frames() {
    let mut all = renderers();
    for alias in ["cartpole", "lunarlander", "acrobot"] {
        let mut env = envs::make(alias).unwrap();
        env.reset(Some(1));
        let mut scene = env.scene();
        scene.overlay(&["step 12".into(), "return 34.50".into(), "action 1".into()]);
        let [x0, y0, x1, y1] = scene.view;
        let (w, h) = ((x1 - x0).round() as u32, (y1 - y0).round() as u32);
        let mut frames = Vec::new();
        for r in all.iter_mut() {
            if r.size() != (w, h) {
                *r = match r.name().starts_with("CPU") {
                    true => Box::new(CpuRenderer::new(w, h).unwrap()),
                    false => Box::new(Renderer::new(w, h).unwrap()),
                };
            }
            frames.push((r.name(), r.render(&scene).unwrap()));
        }
        let cpu = &frames[0].1;
        // the overlay box is 12 + 8.5 x 12 chars wide, 8 + 17 x 3 rows high at the top left
        let dark = (0..59)
            .flat_map(|y| (0..114).map(move |x| (x, y)))
            .filter(|&(x, y)| cpu.pixel(x, y)[..3].iter().all(|&c| c < 80))
            .count();
        assert!(dark > 150, "{alias}: the CPU overlay has {dark} dark glyph pixels");
        for (who, img) in &frames[1..] {
            let unmatched = unmatched_pixels(cpu, img);
            eprintln!("{alias}: {unmatched} pixels of the CPU's and {who}'s frames differ off their common edges");
            assert!((unmatched as f64) < 0.0005 * (w * h) as f64, "{alias}: {unmatched} pixels unmatched in {who}");
        }
    }
}

/// Pixels where `a` and `b` differ by more than 48 in a channel while one of them is flat
/// there (every pixel of its 3 x 3 neighbourhood within 16 of the centre): not an edge of both.
fn unmatched_pixels(a: &RgbaImage, b: &RgbaImage) -> usize {
    let (w, h) = (a.width, a.height);
    let flat = |img: &RgbaImage, x: u32, y: u32| {
        let c = img.pixel(x, y);
        (y.saturating_sub(1)..=(y + 1).min(h - 1))
            .all(|v| (x.saturating_sub(1)..=(x + 1).min(w - 1)).all(|u| close(img.pixel(u, v), [c[0], c[1], c[2]], 16)))
    };
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = a.pixel(x, y);
            !close(b.pixel(x, y), [p[0], p[1], p[2]], 48) && (flat(a, x, y) || flat(b, x, y))
        })
        .count()
}
