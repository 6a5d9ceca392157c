//! Evaluation allocates nothing: a counting global allocator around `evaluate`,
//! `evaluate_traced` and `evaluate_batch` on a hand-built 9×9 table (COG and COGS) under every
//! profile.

use fuzzyc::interp::{Engine, EngineOptions, Trace};
use fuzzyc::ir::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Set only on the thread being measured: the test harness's own threads allocate at
    /// times of their choosing (a slow-test notice under load), which must not count.
    static MEASURED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    // `try_with`: no panic inside the allocator while a thread is being torn down.
    if MEASURED.try_with(Cell::get).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn nine_by_nine(singletons: bool) -> FunctionBlock {
    let mut variables = Arena::default();
    let mut terms = Arena::default();
    let range = Some(Range {
        min: -1.0,
        max: 1.0,
    });
    let mut var = |name: &str, kind, defuzz| {
        variables.push(Variable {
            name: name.into(),
            kind,
            range,
            terms: vec![],
            enabled: true,
            defuzz,
            lock_range: false,
        })
    };
    let e = var("error", VarKind::Input, None);
    let d = var("derror", VarKind::Input, None);
    let v = var(
        "valve",
        VarKind::Output,
        Some(Defuzz {
            method: Some(if singletons {
                DefuzzMethod::Cogs
            } else {
                DefuzzMethod::Cog
            }),
            default: DefaultValue::Nc,
            accu: None,
            lock_previous: false,
            lock_range: false,
            resolution: None,
        }),
    );
    let mut handles = [vec![], vec![], vec![]];
    for (k, var) in [e, d, v].into_iter().enumerate() {
        for i in 0..9 {
            let c = -1.0 + 0.25 * i as f64;
            let shape = if singletons && k == 2 {
                Shape::Singleton { x: Value::Const(c) }
            } else {
                Shape::Triangle {
                    a: Value::Const(c - 0.25),
                    b: Value::Const(c),
                    c: Value::Const(c + 0.25),
                }
            };
            let h = terms.push(Term {
                name: format!("t{i}"),
                variable: var,
                shape,
                height: 1.0,
            });
            handles[k].push(h);
        }
    }
    for (k, var) in [e, d, v].into_iter().enumerate() {
        variables.get_mut(var).terms = handles[k].clone();
    }
    let mut rules = vec![];
    for i in 0..9 {
        for j in 0..9 {
            let out = (i + j).clamp(4, 12) - 4;
            rules.push(Rule {
                number: None,
                antecedent: Antecedent::And {
                    lhs: Box::new(Antecedent::Is {
                        var: e,
                        term: handles[0][i],
                        hedges: vec![],
                    }),
                    rhs: Box::new(Antecedent::Is {
                        var: d,
                        term: handles[1][j],
                        hedges: vec![],
                    }),
                },
                consequents: vec![Consequent {
                    var: v,
                    term: handles[2][out],
                    hedges: vec![],
                    complement: false,
                    weight: 1.0,
                }],
            });
        }
    }
    let mut rule_blocks = Arena::default();
    rule_blocks.push(RuleBlock {
        name: Some("table".into()),
        and: Some(TNorm::Min),
        or: Some(SNorm::Max),
        act: Some(TNorm::Min),
        accu: Some(SNorm::Max),
        enabled: true,
        activation: fuzzyc::ir::Activation::General,
        rules,
    });
    FunctionBlock {
        name: "nine".into(),
        variables,
        terms,
        rule_blocks,
        options: Options::default(),
    }
}

#[test]
fn evaluation_allocates_nothing() {
    for singletons in [false, true] {
        let block = nine_by_nine(singletons);
        for semantics in [Semantics::Iec, Semantics::Jfuzzylogic, Semantics::Fuzzylite] {
            let mut engine = Engine::new(
                &block,
                &EngineOptions {
                    semantics,
                    resolution: None,
                },
            )
            .unwrap();
            let mut trace = Trace::new(&engine);
            let rows: Vec<f64> = (0..200)
                .map(|k| ((k * 37) % 200) as f64 / 100.0 - 1.0)
                .collect();
            let mut batch_out = vec![0.0; 100];
            let mut out = [0.0];
            let before = ALLOCS.load(Ordering::SeqCst);
            MEASURED.with(|m| m.set(true));
            for row in rows.chunks(2) {
                engine.evaluate(row, &mut out);
                engine.evaluate_traced(row, &mut out, &mut trace);
            }
            engine.evaluate_batch(&rows, &mut batch_out);
            engine.evaluate(&[f64::NAN, f64::INFINITY], &mut out);
            MEASURED.with(|m| m.set(false));
            let after = ALLOCS.load(Ordering::SeqCst);
            assert_eq!(after - before, 0, "{semantics:?} singletons={singletons}");
            assert!(batch_out.iter().all(|y| y.is_finite()));
        }
    }
}
