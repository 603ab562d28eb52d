//! rollgen's JIT: the instruction tapes of a model (`runtime::tape`) compiled to native code
//! with Cranelift, as `runtime::dynamic::Kernel`s, so that a spec that was never compiled into
//! the binary runs at nearly the speed of a compiled module.
//!
//! Each tape becomes one function `(p, x, u, ud, out)` of pointers: loads, the four
//! operations and negation in the tape's order, and calls to the runtime's own elementary
//! functions (`runtime::math`, through `extern "C"` shims), so that the results are the tape's
//! and the compiled module's. A `sin` followed by the `cos` of the same register (every angle
//! of the generated code) is one `sin_cos` call, as in the compiled module.
//!
//! This crate holds rollgen's only `unsafe` code: calling the functions Cranelift wrote. It is
//! sound because (1) every kernel checks the slice lengths against what its tape reads and
//! writes before calling, (2) the code reads and writes only through those pointers, at the
//! offsets the tape names, and (3) the code memory lives as long as the kernels, which share
//! it through an `Arc` and never modify it after it is finalised.

use cranelift_codegen::ir::{self, types, AbiParam, InstBuilder, MemFlagsData, StackSlotData, StackSlotKind};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Linkage, Module};
use runtime::dynamic::{Kernel, Kernels, Programs};
use runtime::tape::{Func, Op, Slot, Tape};
use std::collections::HashMap;
use std::sync::Arc;

/// A kernel function: `(p, x, u, ud, out)`.
type Entry = unsafe extern "C" fn(*const f64, *const f64, *const f64, *const f64, *mut f64);

/// The code memory of one model's kernels.
struct Code(#[allow(dead_code)] JITModule);

// SAFETY: after `finalize_definitions` the module's code and data are never written again;
// the kernels only call into it, which any number of threads may do at once.
unsafe impl Send for Code {}
unsafe impl Sync for Code {}

/// One compiled tape.
struct Native {
    entry: Entry,
    /// Lengths each slice must have at least: params, state, inputs, input rates.
    reads: [usize; 4],
    outputs: usize,
    _code: Arc<Code>,
}

impl Kernel for Native {
    fn eval(&self, p: &[f64], x: &[f64], u: &[f64], ud: &[f64], out: &mut [f64]) {
        let r = &self.reads;
        if p.len() < r[0] || x.len() < r[1] || u.len() < r[2] || ud.len() < r[3] || out.len() < self.outputs {
            // Never reached through `RuntimeModel`, which checks the lengths; a NaN is caught
            // downstream as a non-finite value, never read out of bounds.
            out.iter_mut().for_each(|o| *o = f64::NAN);
            return;
        }
        // SAFETY: the lengths were checked against every offset the code reads and writes.
        unsafe { (self.entry)(p.as_ptr(), x.as_ptr(), u.as_ptr(), ud.as_ptr(), out.as_mut_ptr()) }
    }
}

extern "C" fn shim_sin(x: f64) -> f64 {
    runtime::math::sin(x)
}
extern "C" fn shim_cos(x: f64) -> f64 {
    runtime::math::cos(x)
}
extern "C" fn shim_sin_cos(x: f64, out: *mut f64) {
    let (s, c) = runtime::math::sin_cos(x);
    // SAFETY: `out` is the 16-byte stack slot the generated code passes.
    unsafe {
        *out = s;
        *out.add(1) = c;
    }
}
extern "C" fn shim_tan(x: f64) -> f64 {
    runtime::math::tan(x)
}
extern "C" fn shim_sqrt(x: f64) -> f64 {
    runtime::math::sqrt(x)
}
extern "C" fn shim_exp(x: f64) -> f64 {
    runtime::math::exp(x)
}
extern "C" fn shim_ln(x: f64) -> f64 {
    runtime::math::ln(x)
}
extern "C" fn shim_abs(x: f64) -> f64 {
    runtime::math::abs(x)
}
extern "C" fn shim_sign(x: f64) -> f64 {
    runtime::math::sign(x)
}
extern "C" fn shim_powi(x: f64, k: i32) -> f64 {
    runtime::math::powi(x, k)
}
extern "C" fn shim_powf(x: f64, y: f64) -> f64 {
    runtime::math::powf(x, y)
}
extern "C" fn shim_atan2(y: f64, x: f64) -> f64 {
    runtime::math::atan2(y, x)
}

/// The shims by name: (symbol, address, parameters, returns a value).
fn shims() -> Vec<(&'static str, *const u8, Vec<ir::Type>, bool)> {
    let f = types::F64;
    vec![
        ("rollgen_sin", shim_sin as *const u8, vec![f], true),
        ("rollgen_cos", shim_cos as *const u8, vec![f], true),
        ("rollgen_tan", shim_tan as *const u8, vec![f], true),
        ("rollgen_sqrt", shim_sqrt as *const u8, vec![f], true),
        ("rollgen_exp", shim_exp as *const u8, vec![f], true),
        ("rollgen_ln", shim_ln as *const u8, vec![f], true),
        ("rollgen_abs", shim_abs as *const u8, vec![f], true),
        ("rollgen_sign", shim_sign as *const u8, vec![f], true),
        ("rollgen_powi", shim_powi as *const u8, vec![f, types::I32], true),
        ("rollgen_powf", shim_powf as *const u8, vec![f, f], true),
        ("rollgen_atan2", shim_atan2 as *const u8, vec![f, f], true),
        (
            "rollgen_sin_cos",
            shim_sin_cos as *const u8,
            vec![f, types::I64],
            false,
        ),
    ]
}

fn func_symbol(f: Func) -> &'static str {
    match f {
        Func::Sin => "rollgen_sin",
        Func::Cos => "rollgen_cos",
        Func::Tan => "rollgen_tan",
        Func::Sqrt => "rollgen_sqrt",
        Func::Exp => "rollgen_exp",
        Func::Ln => "rollgen_ln",
        Func::Abs => "rollgen_abs",
        Func::Sign => "rollgen_sign",
    }
}

/// Compile every program of a model; an error (an unsupported host, a Cranelift failure)
/// leaves the caller to interpret the tapes instead.
pub fn compile(p: &Programs) -> Result<Kernels, String> {
    let isa = host_isa()?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    for (name, addr, _, _) in shims() {
        builder.symbol(name, addr);
    }
    let mut module = JITModule::new(builder);
    let imports = import_shims(&mut module)?;
    let tapes: Vec<&Tape> = [&p.mass, &p.forcing, &p.velocities, &p.energy, &p.rhs]
        .into_iter()
        .chain(p.linear.iter())
        .collect();
    let ids = define_kernels(&mut module, &imports, &tapes)?;
    module.finalize_definitions().map_err(|e| e.to_string())?;
    Ok(kernels(module, &ids, tapes))
}

/// The host's instruction set with the JIT's settings (64-bit machines only).
fn host_isa() -> Result<cranelift_codegen::isa::OwnedTargetIsa, String> {
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").map_err(|e| e.to_string())?;
    flags
        .set("use_colocated_libcalls", "false")
        .map_err(|e| e.to_string())?;
    flags.set("is_pic", "false").map_err(|e| e.to_string())?;
    let isa = cranelift_native::builder()
        .map_err(|e| format!("the JIT does not support this machine: {e}"))?
        .finish(settings::Flags::new(flags))
        .map_err(|e| e.to_string())?;
    if isa.pointer_type() != types::I64 {
        return Err("the JIT supports 64-bit machines only".into());
    }
    Ok(isa)
}

/// The shims declared as imports of `module`, by name.
fn import_shims(module: &mut JITModule) -> Result<HashMap<&'static str, FuncId>, String> {
    let mut imports = std::collections::HashMap::new();
    for (name, _, params, ret) in shims() {
        let mut sig = module.make_signature();
        sig.params.extend(params.into_iter().map(AbiParam::new));
        if ret {
            sig.returns.push(AbiParam::new(types::F64));
        }
        let id = module
            .declare_function(name, Linkage::Import, &sig)
            .map_err(|e| e.to_string())?;
        imports.insert(name, id);
    }
    Ok(imports)
}

/// One function `kernel{k}` defined in `module` per tape, in order.
fn define_kernels(
    module: &mut JITModule,
    imports: &HashMap<&'static str, FuncId>,
    tapes: &[&Tape],
) -> Result<Vec<FuncId>, String> {
    let mut ids = Vec::new();
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    for (k, tape) in tapes.iter().enumerate() {
        let mut sig = module.make_signature();
        for _ in 0..5 {
            sig.params.push(AbiParam::new(types::I64));
        }
        let id = module
            .declare_function(&format!("kernel{k}"), Linkage::Local, &sig)
            .map_err(|e| e.to_string())?;
        ctx.func.signature = sig;
        ctx.func.name = ir::UserFuncName::user(0, id.as_u32());
        build(module, imports, &mut ctx.func, &mut fctx, tape)?;
        module.define_function(id, &mut ctx).map_err(|e| e.to_string())?;
        module.clear_context(&mut ctx);
        ids.push(id);
    }
    Ok(ids)
}

/// The finalised functions `ids` of `module` as the model's kernels, one per tape.
fn kernels(module: JITModule, ids: &[FuncId], tapes: Vec<&Tape>) -> Kernels {
    let entries: Vec<Entry> = ids
        .iter()
        .map(|id| {
            let code = module.get_finalized_function(*id);
            // SAFETY: the function was defined with exactly this signature above.
            unsafe { std::mem::transmute::<*const u8, Entry>(code) }
        })
        .collect();
    let code = Arc::new(Code(module));
    let mut natives = entries.into_iter().zip(tapes).map(|(entry, t)| {
        let reads = t.reads().map(|r| r.map_or(0, |i| i as usize + 1));
        Box::new(Native {
            entry,
            reads,
            outputs: t.outputs.len(),
            _code: code.clone(),
        }) as Box<dyn Kernel>
    });
    let mut next = || natives.next().expect("one kernel per tape");
    let (mass, forcing, velocities, energy, rhs) = (next(), next(), next(), next(), next());
    Kernels {
        mass,
        forcing,
        velocities,
        energy,
        rhs,
        linear: natives.collect(),
    }
}

/// The body of one kernel.
fn build(
    module: &mut JITModule,
    imports: &std::collections::HashMap<&'static str, FuncId>,
    func: &mut ir::Function,
    fctx: &mut FunctionBuilderContext,
    tape: &Tape,
) -> Result<(), String> {
    let mut b = FunctionBuilder::new(func, fctx);
    let block = b.create_block();
    b.append_block_params_for_function_params(block);
    b.switch_to_block(block);
    let args: Vec<ir::Value> = b.block_params(block).to_vec();
    let (pp, xp, up, udp, outp) = (args[0], args[1], args[2], args[3], args[4]);
    let mem = MemFlagsData::trusted();
    let slot = b.create_sized_stack_slot(StackSlotData::new(StackSlotKind::ExplicitSlot, 16, 3));
    let mut body = Body {
        module,
        imports,
        b,
        refs: std::collections::HashMap::new(),
        tape,
        inputs: [pp, xp, up, udp],
        mem,
        slot,
        regs: Vec::with_capacity(tape.ops.len()),
    };
    let mut k = 0;
    while k < tape.ops.len() {
        k += body.op(k)?;
    }
    body.finish(outp)
}

/// The byte offset of entry `i` of an `f64` array.
fn offset(i: u32) -> Result<i32, String> {
    i32::try_from(u64::from(i) * 8).map_err(|_| "an offset beyond 2 GB".to_string())
}

/// One kernel's body being built: the builder, the shims referenced so far, the pointers
/// to the inputs and the registers (one value per operation of the tape).
struct Body<'a, 'f> {
    module: &'a mut JITModule,
    imports: &'a HashMap<&'static str, FuncId>,
    b: FunctionBuilder<'f>,
    refs: HashMap<&'static str, ir::FuncRef>,
    tape: &'a Tape,
    /// The pointers to the parameters, the state, the inputs and the input rates.
    inputs: [ir::Value; 4],
    mem: MemFlagsData,
    /// The 16 bytes `sin_cos` writes its two results to.
    slot: ir::StackSlot,
    regs: Vec<ir::Value>,
}

impl Body<'_, '_> {
    /// The function reference of shim `name` in this function, declared on first use.
    fn callee(&mut self, name: &'static str) -> ir::FuncRef {
        let (module, imports, b) = (&mut *self.module, self.imports, &mut self.b);
        *self
            .refs
            .entry(name)
            .or_insert_with(|| module.declare_func_in_func(imports[name], b.func))
    }

    /// Operation `k` of the tape, its value pushed as the next register; returns how many
    /// operations it took (two for a `sin` and `cos` of one angle).
    fn op(&mut self, k: usize) -> Result<usize, String> {
        let tape = self.tape;
        let regs = &self.regs;
        let r = |i: &u32| regs[*i as usize];
        let b = &mut self.b;
        let v = match &tape.ops[k] {
            Op::Const(c) => b.ins().f64const(*c),
            Op::Load(s) => {
                let [pp, xp, up, udp] = self.inputs;
                let (base, i) = match *s {
                    Slot::Param(i) => (pp, i),
                    Slot::State(i) => (xp, i),
                    Slot::Input(i) => (up, i),
                    Slot::InputRate(i) => (udp, i),
                };
                b.ins().load(types::F64, self.mem, base, offset(i)?)
            }
            Op::Add(x, y) => b.ins().fadd(r(x), r(y)),
            Op::Sub(x, y) => b.ins().fsub(r(x), r(y)),
            Op::Mul(x, y) => b.ins().fmul(r(x), r(y)),
            Op::Div(x, y) => b.ins().fdiv(r(x), r(y)),
            Op::Neg(x) => b.ins().fneg(r(x)),
            Op::Call(Func::Sin, a) if tape.ops.get(k + 1) == Some(&Op::Call(Func::Cos, *a)) => {
                self.sin_cos(*a);
                return Ok(2);
            }
            Op::Call(func, a) => {
                let f = self.callee(func_symbol(*func));
                let arg = self.regs[*a as usize];
                let call = self.b.ins().call(f, &[arg]);
                self.b.inst_results(call)[0]
            }
            Op::Powi(x, e) => {
                let f = self.callee("rollgen_powi");
                let arg = self.regs[*x as usize];
                let ei = self.b.ins().iconst(types::I32, i64::from(*e));
                let call = self.b.ins().call(f, &[arg, ei]);
                self.b.inst_results(call)[0]
            }
            Op::Sum(start, len) => self.sum(*start, *len),
            Op::Product(start, len) => self.product(*start, *len),
            Op::Powf(x, y) | Op::Atan2(x, y) => {
                let name = if matches!(tape.ops[k], Op::Powf(..)) {
                    "rollgen_powf"
                } else {
                    "rollgen_atan2"
                };
                let f = self.callee(name);
                let (ax, ay) = (self.regs[*x as usize], self.regs[*y as usize]);
                let call = self.b.ins().call(f, &[ax, ay]);
                self.b.inst_results(call)[0]
            }
        };
        self.regs.push(v);
        Ok(1)
    }

    /// `sin` and `cos` of register `a`: one `sin_cos`, as the compiled code does, its two
    /// results pushed as the next two registers.
    fn sin_cos(&mut self, a: u32) {
        let slot = self.slot;
        let f = self.callee("rollgen_sin_cos");
        let b = &mut self.b;
        let addr = b.ins().stack_addr(types::I64, slot, 0);
        let arg = self.regs[a as usize];
        b.ins().call(f, &[arg, addr]);
        let s = b.ins().stack_load(types::I64, types::F64, slot, 0);
        let c = b.ins().stack_load(types::I64, types::F64, slot, 8);
        self.regs.push(s);
        self.regs.push(c);
    }

    /// `Op::Sum(start, len)`: the operands added or subtracted left to right.
    fn sum(&mut self, start: u32, len: u32) -> ir::Value {
        let (b, regs) = (&mut self.b, &self.regs);
        let a = &self.tape.args[start as usize..(start + len) as usize];
        let mut acc = regs[a[0] as usize];
        for &t in &a[1..] {
            let v = regs[(t >> 1) as usize];
            acc = if t & 1 == 1 {
                b.ins().fsub(acc, v)
            } else {
                b.ins().fadd(acc, v)
            };
        }
        acc
    }

    /// `Op::Product(start, len)`: the operands multiplied left to right.
    fn product(&mut self, start: u32, len: u32) -> ir::Value {
        let (b, regs) = (&mut self.b, &self.regs);
        let a = &self.tape.args[start as usize..(start + len) as usize];
        let mut acc = regs[a[0] as usize];
        for &f in &a[1..] {
            acc = b.ins().fmul(acc, regs[f as usize]);
        }
        acc
    }

    /// The outputs stored through `outp`, the return, and the function finalised.
    fn finish(mut self, outp: ir::Value) -> Result<(), String> {
        let b = &mut self.b;
        for (j, reg) in self.tape.outputs.iter().enumerate() {
            let v = self.regs[*reg as usize];
            b.ins().store(self.mem, v, outp, offset(j as u32)?);
        }
        b.ins().return_(&[]);
        b.seal_all_blocks();
        self.b.finalize(self.module.target_config());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use runtime::tape::{Func, Op, Slot, Tape};

    #[test]
    fn native_code_computes_what_the_tape_computes() {
        let t = Tape {
            ops: vec![
                Op::Load(Slot::Param(0)),
                Op::Load(Slot::State(1)),
                Op::Call(Func::Sin, 1),
                Op::Call(Func::Cos, 1),
                Op::Mul(0, 2),
                Op::Load(Slot::Input(0)),
                Op::Sub(4, 5),
                Op::Powi(1, 5),
                Op::Const(2.0),
                Op::Div(7, 8),
                Op::Neg(3),
                Op::Atan2(2, 3),
                Op::Call(Func::Sqrt, 0),
            ],
            outputs: vec![6, 9, 10, 11, 12],
            args: vec![],
        };
        let p = Programs {
            mass: t.clone(),
            forcing: t.clone(),
            velocities: t.clone(),
            energy: t.clone(),
            rhs: t.clone(),
            linear: vec![],
        };
        let k = compile(&p).unwrap();
        let (pv, x, u) = ([3.0], [0.0, 0.7], [0.25]);
        let mut want = [0.0; 5];
        t.eval(&pv, &x, &u, &[], &mut want);
        let mut got = [0.0; 5];
        k.rhs.eval(&pv, &x, &u, &[], &mut got);
        assert_eq!(want, got, "bit for bit");
        // Short slices never reach the code.
        let mut got = [0.0; 5];
        k.rhs.eval(&pv, &[0.0], &u, &[], &mut got);
        assert!(got.iter().all(|v| v.is_nan()));
    }
}
