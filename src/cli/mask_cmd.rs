//! `grasplab mask`: the session's sensor mask, with dead sensors proposed.

use std::path::PathBuf;

use anyhow::{bail, Result};

use crate::data::dead_sensors::dead_sensors;
use crate::data::{Demonstration, Session};

/// `grasplab mask`.
///
/// Without options, prints the masked sensors and the sensors that look dead
/// (constant over at least half of the recordings) and changes nothing.
/// Trained model sets keep the mask they were trained with, so changing the
/// session's mask never breaks them; it applies to the next training run.
#[derive(Debug, Clone, clap::Args)]
pub struct MaskArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Mask these channels (comma-separated or repeated).
    #[arg(long, value_delimiter = ',', value_name = "CHANNEL")]
    pub add: Vec<String>,
    /// Unmask these channels.
    #[arg(long, value_delimiter = ',', value_name = "CHANNEL")]
    pub remove: Vec<String>,
    /// Mask every sensor proposed as dead.
    #[arg(long)]
    pub auto: bool,
    /// Unmask everything first.
    #[arg(long)]
    pub clear: bool,
}

/// Runs `mask`.
pub fn run(a: &MaskArgs) -> Result<()> {
    let mut session = Session::load(&a.session)?;
    let names: Vec<&str> = session.profile.channels.iter().map(|c| c.name.as_str()).collect();
    for n in a.add.iter().chain(&a.remove) {
        if !names.contains(&n.as_str()) {
            bail!("{n:?} is not a channel of profile {:?} (its channels: {})", session.profile.name, names.join(", "));
        }
    }
    let demos: Vec<&Demonstration> = session.demonstrations.iter().collect();
    let dead = dead_sensors(&session.profile, &demos);
    let mut mask = if a.clear { crate::data::SensorMask::none() } else { session.mask.clone() };
    for n in &a.add {
        mask.insert(n.clone());
    }
    for n in &a.remove {
        mask.remove(n);
    }
    if a.auto {
        for d in &dead {
            mask.insert(d.channel.clone());
        }
    }
    for d in &dead {
        let state = if mask.contains(&d.channel) { "masked" } else { "not masked" };
        println!("dead? {}: {} ({state})", d.channel, d.reason);
    }
    // A sensor dead for one user only: recognition leaves it out of that
    // user's recordings by itself (pipeline::dead_sensors), so it is reported,
    // not proposed for everyone's mask.
    for u in &session.users {
        let Some((never, _)) = crate::pipeline::dead_sensors::never_moved(&session, &u.id) else { continue };
        for d in never {
            if !dead.iter().any(|x| x.channel == d.channel) && !mask.contains(&d.channel) {
                println!(
                    "dead for {}? {}: constant in all {} of their recordings (recognition leaves it out for them)",
                    u.id, d.channel, d.of
                );
            }
        }
    }
    let changed = mask != session.mask;
    let list = |m: &crate::data::SensorMask| {
        if m.len() == 0 {
            "none".to_string()
        } else {
            m.names().collect::<Vec<_>>().join(", ")
        }
    };
    if changed {
        println!("mask was: {}", list(&session.mask));
        session.mask = mask;
        session.save(&a.session)?;
        println!("mask now: {} (saved; model sets keep the mask they were trained with)", list(&session.mask));
    } else {
        println!("mask: {}", list(&session.mask));
    }
    Ok(())
}
