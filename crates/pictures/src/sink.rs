//! The run sink that draws a run: a picture at chosen output frames, a contact sheet of them
//! (each labelled with its time) and plots of the metrics at the end.

use crate::labels::labelled_contact_sheet;
use crate::plots::plot_runs;
use crate::probe_plots::{plot_lobovsky, plot_probes};
use crate::render::{picture, save};
use image::RgbImage;
use springsph_io::{remove_partials, OutputError, OutputFolder};
use springsph_scenes::{Frame, RenderSettings, RunSink, RunView, SinkError, Summary};

/// Draws a run into an [`OutputFolder`]: `renders/render_NNNNN.png` at `output.render.pictures`
/// frames spread evenly from the first to the last, `contact_sheet.png` of them, and
/// `plots/*.png` and `.svg` of the metrics (and of the probes, if any).
#[derive(Debug)]
pub struct PictureSink {
    folder: OutputFolder,
    /// The pictures drawn so far, with their times.
    pictures: Vec<(f64, RgbImage)>,
    renders_ready: bool,
}

impl PictureSink {
    /// A sink drawing into `folder`.
    pub fn new(folder: OutputFolder) -> Self {
        Self {
            folder,
            pictures: Vec::new(),
            renders_ready: false,
        }
    }
}

/// The render settings of a run that renders pictures.
fn settings<'a>(run: &RunView<'a>) -> Option<&'a RenderSettings> {
    run.scene.output.render.as_ref().filter(|r| r.pictures > 0)
}

/// Output frames between pictures: the pictures spread from the first frame to the last.
fn stride(run: &RunView<'_>, settings: &RenderSettings) -> u64 {
    let gaps = u64::from(settings.pictures.saturating_sub(1)).max(1);
    run.total_frames().saturating_sub(1).div_ceil(gaps).max(1)
}

impl RunSink for PictureSink {
    fn start(&mut self, run: &RunView<'_>) -> Result<(), SinkError> {
        let Some(settings) = settings(run) else {
            return Ok(());
        };
        if run.resumed {
            // The pictures the run drew before its checkpoint, for the contact sheet.
            let stride = stride(run, settings);
            let times = run.record.metrics.column("time_s").unwrap_or_default();
            for index in (0..run.record.frame_index).step_by(stride as usize) {
                if self.pictures.len() >= settings.pictures as usize {
                    break;
                }
                let path = self.folder.root().join(OutputFolder::render(index));
                let picture = image::open(&path)
                    .map_err(|e| OutputError::io(&path, e))?
                    .to_rgb8();
                let time = times.get(index as usize).copied().unwrap_or(f64::NAN);
                self.pictures.push((time, picture));
            }
        }
        Ok(())
    }

    fn frame(&mut self, run: &RunView<'_>, frame: &Frame) -> Result<(), SinkError> {
        let Some(settings) = settings(run) else {
            return Ok(());
        };
        let due = frame.index.is_multiple_of(stride(run, settings)) || frame.last;
        if !due || self.pictures.len() >= settings.pictures as usize {
            return Ok(());
        }
        if !self.renders_ready {
            let dir = self.folder.renders_dir();
            std::fs::create_dir_all(&dir).map_err(|e| OutputError::io(&dir, e))?;
            remove_partials(&dir)?;
            self.renders_ready = true;
        }
        let image = picture(settings, run.sim);
        save(
            &image,
            &self.folder.root().join(OutputFolder::render(frame.index)),
        )?;
        self.pictures.push((frame.time, image));
        Ok(())
    }

    fn finish(&mut self, run: &RunView<'_>, _summary: &Summary) -> Result<(), SinkError> {
        if let Some(sheet) = labelled_contact_sheet(&self.pictures, 3)? {
            save(&sheet, &self.folder.contact_sheet())?;
        }
        plot_runs(
            &[(String::new(), run.record.metrics.clone())],
            &self.folder.plots_dir(),
        )?;
        if let Some(probes) = run.record.scene_metrics.probes() {
            plot_probes(probes, &self.folder.plots_dir())?;
            if let Some(lobovsky) = run.record.scene_metrics.lobovsky() {
                plot_lobovsky(lobovsky, probes, &self.folder.plots_dir())?;
            }
        }
        Ok(())
    }
}
