//! Gradients against finite differences, and overfitting a handful of clouds.

use burn::module::{Module, ModuleMapper, Param};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::input::{CloudInput, NetInput};
use flowbot_flowprojnet::loss::{LossConfig, Targets, loss};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use flowbot_flowprojnet::weights::named_tensors;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The flex device's random generator is global: the tests here seed it and initialise networks
/// one at a time, or each one's initial weights would depend on the others' timing.
static DEVICE_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn clouds(n: usize, count: usize, seed: u64) -> Vec<LabelledCloud> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|i| cabinet(&mut rng, n, i % 2 == 1))
        .collect()
}

fn total_loss(
    model: &FlowProjNet,
    cfg: &ModelConfig,
    data: &[LabelledCloud],
    device: &Device,
) -> Tensor<1> {
    let inputs: Vec<CloudInput> = data.iter().map(|c| c.input.clone()).collect();
    let refs: Vec<&LabelledCloud> = data.iter().collect();
    let x = NetInput::build(&inputs, cfg, device).unwrap();
    let t = Targets::build(&refs, &LossConfig::default(), device);
    loss(&model.forward(&x), &t, &LossConfig::default()).total
}

/// Adds `delta` to element `index` of the parameter at `target`.
struct Nudge {
    path: Vec<String>,
    target: String,
    index: usize,
    delta: f32,
}

impl ModuleMapper for Nudge {
    fn enter_module(&mut self, name: &str, _: &str) {
        self.path.push(name.to_string());
    }
    fn exit_module(&mut self, _: &str, _: &str) {
        self.path.pop();
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        if self.path.join(".") != self.target {
            return param;
        }
        let t = param.val();
        let dims = t.dims();
        let mut v = t.to_data().try_to_vec::<f32>().unwrap();
        v[self.index] += self.delta;
        let mut p = Param::from_tensor(Tensor::<D>::from_data(
            TensorData::new(v, dims),
            &t.device(),
        ));
        p.id = param.id;
        p
    }
}

fn nudged(model: &FlowProjNet, target: &str, index: usize, delta: f32) -> FlowProjNet {
    model.clone().map(&mut Nudge {
        path: Vec::new(),
        target: target.to_string(),
        index,
        delta,
    })
}

#[test]
fn when_finite_differences_expect_autodiff_gradients() {
    let _rng = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex();
    device.seed(11);
    let cfg = ModelConfig::tiny(48);
    let data = clouds(48, 2, 21);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let ad = Device::flex().autodiff();
    let model_ad = model.clone().to_device(&ad).train();
    let grads = total_loss(&model_ad, &cfg, &data, &ad).backward();
    let grad_of = |name: &str| -> Vec<f32> {
        let mut out = None;
        struct Find<'a> {
            path: Vec<String>,
            name: &'a str,
            grads: &'a burn::tensor::Gradients,
            out: &'a mut Option<Vec<f32>>,
        }
        impl burn::module::ModuleVisitor for Find<'_> {
            fn enter_module(&mut self, n: &str, _: &str) {
                self.path.push(n.to_string());
            }
            fn exit_module(&mut self, _: &str, _: &str) {
                self.path.pop();
            }
            fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
                if self.path.join(".") == self.name {
                    let g = p.val().grad(self.grads).expect("gradient");
                    *self.out = Some(g.to_data().try_to_vec::<f32>().unwrap());
                }
            }
        }
        model_ad.visit(&mut Find {
            path: Vec::new(),
            name,
            grads: &grads,
            out: &mut out,
        });
        out.expect(name)
    };
    let plain = |m: &FlowProjNet| -> f64 {
        total_loss(m, &cfg, &data, &device)
            .to_data()
            .try_to_vec::<f32>()
            .unwrap()[0] as f64
    };
    let names: Vec<String> = named_tensors(&model).into_iter().map(|t| t.name).collect();
    let mut checked = 0;
    for name in [
        "head.1.weight",
        "fp1.skip.weight",
        "sa2.feat.weight",
        "sa1.rel.weight",
        "class_head.1.bias",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} not in {names:?}");
        let g = grad_of(name);
        // The two largest-magnitude entries of this tensor.
        let mut order: Vec<usize> = (0..g.len()).collect();
        order.sort_by(|&a, &b| g[b].abs().total_cmp(&g[a].abs()));
        for &i in order.iter().take(2) {
            let eps = 1e-2f32;
            let fd = (plain(&nudged(&model, name, i, eps)) - plain(&nudged(&model, name, i, -eps)))
                / (2.0 * eps as f64);
            let ad = g[i] as f64;
            let tol = 0.05 * ad.abs().max(fd.abs()) + 2e-4;
            assert!(
                (fd - ad).abs() <= tol,
                "{name}[{i}]: finite difference {fd}, autodiff {ad}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 10);
}

#[test]
fn when_training_on_few_clouds_expect_near_zero_loss() {
    let _rng = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex().autodiff();
    device.seed(3);
    let cfg = ModelConfig::tiny(48);
    let data = clouds(48, 4, 5);
    let mut model = FlowProjNet::new(&cfg, &device).unwrap();
    let mut optim = AdamConfig::new().init();
    let first = total_loss(&model, &cfg, &data, &device)
        .into_data()
        .try_to_vec::<f32>()
        .unwrap()[0];
    let mut last = first;
    for step in 0..300 {
        let l = total_loss(&model, &cfg, &data, &device);
        last = l.to_data().try_to_vec::<f32>().unwrap()[0];
        let grads = GradientsParams::from_grads(l.backward(), &model);
        let lr = if step < 200 { 1e-2 } else { 3e-3 };
        model = optim.step(lr, model, grads);
    }
    println!("overfit: loss {first} → {last}");
    assert!(last < 0.05 * first && last < 0.02, "loss {first} → {last}");
}

/// Every parameter's gradient, by module path.
#[cfg(feature = "train")]
fn gradient_values(model: &FlowProjNet, grads: &GradientsParams) -> Vec<(String, Vec<f32>)> {
    struct Collect<'a> {
        path: Vec<String>,
        grads: &'a GradientsParams,
        out: Vec<(String, Vec<f32>)>,
    }
    impl burn::module::ModuleVisitor for Collect<'_> {
        fn enter_module(&mut self, n: &str, _: &str) {
            self.path.push(n.to_string());
        }
        fn exit_module(&mut self, _: &str, _: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let g = self
                .grads
                .get::<D>(p.id)
                .unwrap_or_else(|| panic!("no gradient for {}", self.path.join(".")));
            self.out.push((
                self.path.join("."),
                g.to_data().try_to_vec::<f32>().unwrap(),
            ));
        }
    }
    let mut c = Collect {
        path: Vec::new(),
        grads,
        out: Vec::new(),
    };
    model.visit(&mut c);
    c.out
}

#[cfg(feature = "train")]
#[test]
fn when_the_batch_is_split_over_shards_expect_the_whole_batch_loss_and_gradients() {
    use flowbot_flowprojnet::trainer::Trainer;
    let _rng = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex();
    device.seed(17);
    let cfg = ModelConfig::tiny(48);
    let data = clouds(48, 5, 23);
    let refs: Vec<&LabelledCloud> = data.iter().collect();
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let trainer = Trainer::new(model, cfg, LossConfig::default(), &AdamConfig::new());
    let (whole_loss, whole) = trainer.gradients(&refs, 1).unwrap();
    let whole = gradient_values(&trainer.model, &whole);
    assert!(!whole.is_empty());
    // 2 shards of 3 + 2 clouds (unequal shares) and 5 shards of one cloud each.
    for shards in [2, 5] {
        let (loss, grads) = trainer.gradients(&refs, shards).unwrap();
        let rel = (loss.total - whole_loss.total).abs() / whole_loss.total.abs();
        assert!(
            rel < 1e-5,
            "{shards} shards: loss {loss:?}, whole {whole_loss:?}"
        );
        let split = gradient_values(&trainer.model, &grads);
        assert_eq!(split.len(), whole.len());
        for ((name, a), (_, b)) in whole.iter().zip(&split) {
            let scale = a.iter().fold(0f32, |m, x| m.max(x.abs())).max(1e-6);
            let worst = a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                worst <= 1e-4 * scale,
                "{shards} shards, {name}: largest difference {worst}, largest gradient {scale}"
            );
        }
    }
}
