//! Rewrites what can be recovered from an unfinished (e.g. SIGKILLed) bag as a new,
//! finished bag that `ros2 bag info/play` and `rosbags` read.
//!
//! ```text
//! bag_repair SRC DST_DIR
//! ```

use std::process::ExitCode;

use ema_bag::{repair, WriterOptions};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [src, dst] = args.as_slice() else {
        eprintln!("usage: bag_repair SRC DST_DIR");
        return ExitCode::from(2);
    };
    match repair(src, dst, WriterOptions::default()) {
        Ok((summary, report)) => {
            for f in &report.files {
                println!(
                    "{}: {} messages from {} complete chunk(s), {} corrupt chunk(s) skipped, \
                     {} tail bytes dropped ({})",
                    f.path.display(),
                    f.messages,
                    f.complete_chunks,
                    f.corrupt_chunks.len(),
                    f.tail_bytes,
                    f.tail
                );
            }
            println!(
                "wrote {} ({} messages)",
                summary.dir.display(),
                summary.message_count
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("bag_repair: {e}");
            ExitCode::from(2)
        }
    }
}
