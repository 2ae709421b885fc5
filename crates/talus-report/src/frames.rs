//! The frames of a run folder (observer `frames`): their list, the shapes of the bodies, and
//! the bricks of the first frame (the initial state) and of the last (the deposit).

use crate::deposit::{self, Brick};
use std::path::Path;
use talus_obs_frames::{FrameEntry, ShapesFile};

/// The bricks of the frame file `path`.
fn frame_bricks(path: &Path, shapes: &ShapesFile) -> Result<Vec<Brick>, String> {
    deposit::bricks(&talus_obs_frames::read_frame(path)?, shapes)
}

/// The frames of one run, the first and the last read.
pub(crate) struct RunFrames {
    /// Every frame, by increasing time.
    pub(crate) list: Vec<FrameEntry>,
    /// The shapes of the bodies (`shapes.json`).
    shapes: ShapesFile,
    /// The bricks of the first frame.
    pub(crate) initial: Vec<Brick>,
    /// The bricks of the last frame.
    pub(crate) fin: Vec<Brick>,
}

impl RunFrames {
    /// Lists the frames of `run_dir` and reads the first and the last; an error without any.
    pub(crate) fn read(run_dir: &Path) -> Result<Self, String> {
        let list = talus_obs_frames::list_frames(run_dir)?;
        let shapes = talus_obs_frames::read_shapes(run_dir)?;
        let (first, last) = (&list[0], &list[list.len() - 1]);
        let initial = frame_bricks(&first.path, &shapes)?;
        let fin = frame_bricks(&last.path, &shapes)?;
        Ok(RunFrames {
            list,
            shapes,
            initial,
            fin,
        })
    }

    /// The first frame.
    pub(crate) fn first(&self) -> &FrameEntry {
        &self.list[0]
    }

    /// The last frame.
    pub(crate) fn last(&self) -> &FrameEntry {
        &self.list[self.list.len() - 1]
    }

    /// The bricks of frame `k` (the first and the last as already read).
    pub(crate) fn bricks(&self, k: usize) -> Result<Vec<Brick>, String> {
        if k == 0 {
            Ok(self.initial.clone())
        } else if k == self.list.len() - 1 {
            Ok(self.fin.clone())
        } else {
            frame_bricks(&self.list[k].path, &self.shapes)
        }
    }
}
