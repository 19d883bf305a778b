//! One time-to-pixel mapping for the timeline and the channel plots (issue
//! 12, item 2): after a few frames the plots' data area spans exactly the
//! timeline's bars, at several window widths, so a boundary can be read
//! against a signal as in ELAN and Praat.

use std::path::PathBuf;

use grasplab::app::LoadedSession;
use grasplab::ui::headless::Headless;
use grasplab::ui::timeline::bars_x;

fn sample() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")
}

#[test]
fn the_channel_plots_data_area_is_under_the_timeline_bars() {
    for width in [1000.0, 1400.0, 1900.0] {
        let mut h = Headless::new(width, 900.0);
        let loaded = LoadedSession::open(&sample()).expect("the sample opens");
        let profile = loaded.session.profile.clone();
        h.app_mut().open_loaded(loaded);
        let plotted = ["index_mpj", "tac_index_tip"];
        h.app_mut().channels_mut().set_chosen(plotted.iter().filter_map(|n| profile.index_of(n)).collect());
        for _ in 0..4 {
            let _ = h.frame();
        }
        let (bl, br) = bars_x(h.ctx()).expect("the timeline was drawn");
        let (pl, pr) = h.app_mut().channels_mut().last_data_area().expect("a plot was drawn");
        assert!((bl - pl).abs() < 1.0 && (br - pr).abs() < 1.0, "width {width}: bars {bl}..{br}, plot {pl}..{pr}");
    }
}

#[test]
fn at_three_zoom_levels_the_plots_show_the_timelines_span_under_its_bars() {
    use grasplab::app::time::TimeView;
    use grasplab::app::TimeCommand;
    let mut h = Headless::new(1400.0, 900.0);
    let loaded = LoadedSession::open(&sample()).expect("the sample opens");
    let profile = loaded.session.profile.clone();
    h.app_mut().open_loaded(loaded);
    h.app_mut().channels_mut().set_chosen(["index_mpj"].iter().filter_map(|n| profile.index_of(n)).collect());
    for view in
        [TimeView { start: 0.0, span: 11.0 }, TimeView { start: 2.0, span: 4.0 }, TimeView { start: 3.1, span: 0.5 }]
    {
        h.app_mut().apply(TimeCommand::SetView(view));
        for _ in 0..4 {
            let _ = h.frame();
        }
        let shown = h.app().view();
        let (bl, br) = bars_x(h.ctx()).expect("the timeline was drawn");
        let (pl, pr) = h.app_mut().channels_mut().last_data_area().expect("a plot was drawn");
        let (t0, t1) = h.app_mut().channels_mut().last_time_range().expect("a plot was drawn");
        // Same pixels and same seconds: every time sits at the same x in both.
        assert!((bl - pl).abs() < 1.0 && (br - pr).abs() < 1.0, "{view:?}: bars {bl}..{br}, plot {pl}..{pr}");
        let px_per_s = f64::from(br - bl) / shown.span;
        assert!(((t0 - shown.start) * px_per_s).abs() < 1.0, "{view:?}: plot starts at {t0}, timeline {}", shown.start);
        assert!(((t1 - shown.end()) * px_per_s).abs() < 1.0, "{view:?}: plot ends at {t1}, timeline {}", shown.end());
    }
}
