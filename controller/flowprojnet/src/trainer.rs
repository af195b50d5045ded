//! One optimisation step: forward on the autodiff device, loss, backward, Adam update.
//!
//! The flex backend runs one operation at a time on one core, so a step splits its batch into
//! shards, one per rayon thread. Each shard runs forward and backward on its own fork of the
//! network (its own autodiff graph); its loss is scaled by its share of the batch, so the summed
//! gradients are the full batch's. The shard count only changes the order of floating-point sums.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsAccumulator, GradientsParams, ModuleOptimizer};
use burn::tensor::Device;
use rayon::prelude::*;

use crate::cloud::LabelledCloud;
use crate::config::ModelConfig;
use crate::input::{CloudInput, InputError, NetInput};
use crate::loss::{LossConfig, LossValues, Targets, loss};
use crate::model::FlowProjNet;

/// The network being trained and its optimiser.
pub struct Trainer {
    /// Network on the autodiff device.
    pub model: FlowProjNet,
    /// Adam state.
    pub optim: ModuleOptimizer,
    /// Network configuration.
    pub cfg: ModelConfig,
    /// Loss weights.
    pub loss: LossConfig,
    /// Autodiff device.
    pub device: Device,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("cfg", &self.cfg)
            .field("loss", &self.loss)
            .finish()
    }
}

impl Trainer {
    /// Train `model` (moved to the autodiff flex device) with Adam.
    pub fn new(model: FlowProjNet, cfg: ModelConfig, loss: LossConfig, adam: &AdamConfig) -> Self {
        let device = Device::flex().autodiff();
        Trainer {
            model: model.to_device(&device).train(),
            optim: adam.init(),
            cfg,
            loss,
            device,
        }
    }

    /// One step on `clouds` at learning rate `lr`, its batch split over the rayon threads of the
    /// current pool (module docs); the loss before the update.
    pub fn step(&mut self, clouds: &[&LabelledCloud], lr: f64) -> Result<LossValues, InputError> {
        self.step_sharded(clouds, lr, rayon::current_num_threads())
    }

    /// One step with the batch split into `shards` parts (at most one per cloud; 1: no split).
    pub fn step_sharded(
        &mut self,
        clouds: &[&LabelledCloud],
        lr: f64,
        shards: usize,
    ) -> Result<LossValues, InputError> {
        let (values, grads) = self.gradients(clouds, shards)?;
        self.model = self.optim.step(lr, self.model.clone(), grads);
        Ok(values)
    }

    /// The batch loss on `clouds` and its gradients, computed in `shards` parts (module docs).
    pub fn gradients(
        &self,
        clouds: &[&LabelledCloud],
        shards: usize,
    ) -> Result<(LossValues, GradientsParams), InputError> {
        if clouds.is_empty() {
            return Err(InputError::Empty);
        }
        let shards = shards.clamp(1, clouds.len());
        if shards == 1 {
            return shard_gradients(&self.model, clouds, 1.0, self);
        }
        let per = clouds.len().div_ceil(shards);
        let total = clouds.len() as f32;
        let parts: Vec<&[&LabelledCloud]> = clouds.chunks(per).collect();
        let forks: Vec<FlowProjNet> = parts
            .iter()
            .map(|_| self.model.clone().fork(&self.device))
            .collect();
        let results: Vec<Result<(LossValues, GradientsParams), InputError>> = parts
            .par_iter()
            .zip(forks.par_iter())
            .map(|(part, fork)| shard_gradients(fork, part, part.len() as f32 / total, self))
            .collect();
        let mut acc = GradientsAccumulator::<FlowProjNet>::new();
        let mut values = LossValues::default();
        for r in results {
            let (v, g) = r?;
            values.total += v.total;
            values.flow += v.flow;
            values.projection += v.projection;
            values.class += v.class;
            acc.accumulate(&self.model, g);
        }
        Ok((values, acc.grads()))
    }

    /// The network without autodiff (for validation and saving).
    pub fn valid_model(&self) -> FlowProjNet {
        self.model.valid()
    }
}

/// Forward and backward of `model` on `clouds`, the loss scaled by `share` (the shard's part of
/// the batch); the scaled loss terms and the gradients.
fn shard_gradients(
    model: &FlowProjNet,
    clouds: &[&LabelledCloud],
    share: f32,
    trainer: &Trainer,
) -> Result<(LossValues, GradientsParams), InputError> {
    let inputs: Vec<CloudInput> = clouds.iter().map(|c| c.input.clone()).collect();
    let x = NetInput::build(&inputs, &trainer.cfg, &trainer.device)?;
    let t = Targets::build(clouds, &trainer.loss, &trainer.device);
    let out = model.forward(&x);
    let l = loss(&out, &t, &trainer.loss);
    let v = l.values();
    let values = LossValues {
        total: v.total * share,
        flow: v.flow * share,
        projection: v.projection * share,
        class: v.class * share,
    };
    let total = if share == 1.0 {
        l.total
    } else {
        l.total.mul_scalar(share)
    };
    Ok((values, GradientsParams::from_grads(total.backward(), model)))
}

/// Loss of `model` (without autodiff) on `clouds`.
pub fn evaluate(
    model: &FlowProjNet,
    cfg: &ModelConfig,
    loss_cfg: &LossConfig,
    clouds: &[&LabelledCloud],
) -> Result<LossValues, InputError> {
    let device = Device::flex();
    let inputs: Vec<CloudInput> = clouds.iter().map(|c| c.input.clone()).collect();
    let x = NetInput::build(&inputs, cfg, &device)?;
    let t = Targets::build(clouds, loss_cfg, &device);
    Ok(loss(&model.forward(&x), &t, loss_cfg).values())
}
