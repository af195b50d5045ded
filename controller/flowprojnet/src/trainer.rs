//! One optimisation step: forward on the autodiff device, loss, backward, Adam update.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::Device;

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

    /// One step on `clouds` at learning rate `lr`; the loss before the update.
    pub fn step(&mut self, clouds: &[&LabelledCloud], lr: f64) -> Result<LossValues, InputError> {
        let inputs: Vec<CloudInput> = clouds.iter().map(|c| c.input.clone()).collect();
        let x = NetInput::build(&inputs, &self.cfg, &self.device)?;
        let t = Targets::build(clouds, &self.loss, &self.device);
        let out = self.model.forward(&x);
        let l = loss(&out, &t, &self.loss);
        let values = l.values();
        let grads = GradientsParams::from_grads(l.total.backward(), &self.model);
        self.model = self.optim.step(lr, self.model.clone(), grads);
        Ok(values)
    }

    /// The network without autodiff (for validation and saving).
    pub fn valid_model(&self) -> FlowProjNet {
        self.model.valid()
    }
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
