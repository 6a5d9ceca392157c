#!/usr/bin/env python3
"""Random fuzzylite engines, evaluated by pyfuzzylite 8.0.6 and by `fuzzyc eval`.

    pip install pyfuzzylite==8.0.6 && cargo build --release -p fuzzyc
    python3 scripts/conformance/random_fll.py [--seed S] [--n N] [--keep DIR]

Each seed draws an engine: 1-3 inputs, 1-2 outputs (Mamdani with every integral
defuzzifier, Takagi-Sugeno, or Tsukamoto), every term class, t-norm, s-norm, hedge (in
conditions and conclusions) and activation method, rule weights, lock-range and
lock-previous, sometimes a second rule block. pyfuzzylite's exporter writes 3 decimals, so
the reference is the engine it reads back from its own FLL. Both evaluate 30 points (10 %
beyond each input's range) in order on one engine; a seed is reported when an output differs
by more than 1e-6 of its range, or when fuzzyc refuses the file. Outputs of a maximum or
bisector defuzzifier can differ where the maximum (or the half area) is tied to the last bit
and the two compute a membership differently in that bit (numpy's exp is not glibc's).
"""
import math, os, random, sys, warnings

import campaign

try:
    import fuzzylite as fl
except ImportError:
    sys.exit("random_fll.py needs pyfuzzylite 8.0.6: pip install pyfuzzylite==8.0.6")

def rterm(rng, name, lo, hi):
    """A random term of any fuzzylite class on [lo, hi]."""
    w=hi-lo; a=sorted(rng.uniform(lo,hi) for _ in range(4))
    c=rng.uniform(lo,hi); s=rng.uniform(0.05,0.4)*w
    kinds=['tri','trap','gauss','gp','bell','sig','s','z','pi','ramp','rect','cos','spike','concave','sigd','sigp','semi','arc','binary','discrete']
    k=rng.choice(kinds)
    h=round(rng.choice([1.0,1.0,1.0,rng.uniform(0.3,1.0)]),3)
    if k=='tri': t=fl.Triangle(name,a[0],a[1],a[2],h)
    elif k=='trap': t=fl.Trapezoid(name,*a,h)
    elif k=='gauss': t=fl.Gaussian(name,c,s,h)
    elif k=='gp': t=fl.GaussianProduct(name,a[0],s,a[2],s*0.7,h)
    elif k=='bell': t=fl.Bell(name,c,s,rng.uniform(0.5,4),h)
    elif k=='sig': t=fl.Sigmoid(name,c,rng.choice([-1,1])*rng.uniform(2,30)/w,h)
    elif k=='s': t=fl.SShape(name,a[0],a[2],h)
    elif k=='z': t=fl.ZShape(name,a[0],a[2],h)
    elif k=='pi': t=fl.PiShape(name,*a,h)
    elif k=='ramp': t=fl.Ramp(name,*(a[0:2] if rng.random()<0.5 else a[1::-1]),h)
    elif k=='rect': t=fl.Rectangle(name,a[0],a[2],h)
    elif k=='cos': t=fl.Cosine(name,c,s*2,h)
    elif k=='spike': t=fl.Spike(name,c,s*2,h)
    elif k=='concave': t=fl.Concave(name,c,c+rng.choice([-1,1])*s,h)
    elif k=='sigd': t=fl.SigmoidDifference(name,a[0],rng.uniform(2,30)/w,rng.uniform(2,30)/w,a[2],h)
    elif k=='sigp': t=fl.SigmoidProduct(name,a[0],rng.uniform(2,30)/w,-rng.uniform(2,30)/w,a[2],h)
    elif k=='semi': t=fl.SemiEllipse(name,a[0],a[2],h)
    elif k=='arc': t=fl.Arc(name,a[0],a[2],h)
    elif k=='binary': t=fl.Binary(name,c,rng.choice([-1,1])*math.inf,h)
    else:
        xs=sorted(rng.uniform(lo,hi) for _ in range(rng.randint(2,5)))
        t=fl.Discrete(name,[v for x in xs for v in (x,rng.uniform(0,1))],h)
    return t
def engine(rng, sugeno):
    """A random engine (Takagi-Sugeno when `sugeno`)."""
    nin=rng.randint(1,3)
    ins=[]
    for i in range(nin):
        lo=round(rng.uniform(-10,5),3); hi=round(lo+rng.uniform(1,20),3)
        v=fl.InputVariable(name=f'in{i}',minimum=lo,maximum=hi,lock_range=rng.random()<0.3)
        v.terms=[rterm(rng,f't{j}',lo,hi) for j in range(rng.randint(2,4))]
        ins.append(v)
    nout=rng.randint(1,2); outs=[]
    for i in range(nout):
        lo=round(rng.uniform(-10,5),3); hi=round(lo+rng.uniform(1,20),3)
        tsu = (not sugeno) and rng.random()<0.2
        if tsu:
            d=rng.choice([fl.WeightedAverage(),fl.WeightedSum()])
            terms=[]
            for j in range(rng.randint(2,4)):
                a,b=sorted(round(rng.uniform(lo,hi),3) for _ in range(2))
                if rng.random()<0.5: a,b=b,a
                k=rng.choice(['ramp','sig','s','z','concave'])
                if k=='ramp': terms.append(fl.Ramp(f'o{j}',a,b))
                elif k=='sig': terms.append(fl.Sigmoid(f'o{j}',(a+b)/2,rng.choice([-1,1])*rng.uniform(2,20)/(hi-lo)))
                elif k=='s': terms.append(fl.SShape(f'o{j}',min(a,b),max(a,b)))
                elif k=='z': terms.append(fl.ZShape(f'o{j}',min(a,b),max(a,b)))
                else: terms.append(fl.Concave(f'o{j}',a,b))
            agg=None
        elif sugeno:
            d=rng.choice([fl.WeightedAverage(),fl.WeightedSum()])
            terms=[]
            for j in range(rng.randint(2,4)):
                if rng.random()<0.6: terms.append(fl.Constant(f'o{j}',round(rng.uniform(lo,hi),3)))
                else:
                    t=fl.Linear(f'o{j}',[round(rng.uniform(-2,2),3) for _ in range(nin+1)]); terms.append(t)
            agg=None if rng.random()<0.5 else rng.choice([fl.Maximum(),fl.AlgebraicSum()])
        else:
            d=rng.choice([fl.Centroid(),fl.Bisector(),fl.MeanOfMaximum(),fl.LargestOfMaximum(),fl.SmallestOfMaximum()])
            d.resolution=rng.choice([100,200,500])
            terms=[rterm(rng,f'o{j}',lo,hi) for j in range(rng.randint(2,4))]
            agg=rng.choice([fl.Maximum(),fl.AlgebraicSum(),fl.BoundedSum(),fl.NormalizedSum(),fl.EinsteinSum(),fl.HamacherSum(),fl.DrasticSum(),fl.NilpotentMaximum(),fl.UnboundedSum()])
        v=fl.OutputVariable(name=f'out{i}',minimum=lo,maximum=hi,lock_range=rng.random()<0.3,aggregation=agg,defuzzifier=d,
                            default_value=rng.choice([math.nan,round(rng.uniform(lo,hi),3)]),lock_previous=rng.random()<0.2)
        v.terms=terms
        outs.append(v)
    e=fl.Engine('rand',input_variables=ins,output_variables=outs)
    tn=[fl.Minimum(),fl.AlgebraicProduct(),fl.BoundedDifference(),fl.DrasticProduct(),fl.EinsteinProduct(),fl.HamacherProduct(),fl.NilpotentMinimum()]
    sn=[fl.Maximum(),fl.AlgebraicSum(),fl.BoundedSum(),fl.NormalizedSum(),fl.EinsteinSum(),fl.HamacherSum(),fl.DrasticSum(),fl.NilpotentMaximum(),fl.UnboundedSum()]
    act=rng.choice([fl.General(),fl.General(),fl.First(rng.randint(1,3),round(rng.uniform(0,0.5),2)),fl.Last(rng.randint(1,3),round(rng.uniform(0,0.5),2)),fl.Highest(rng.randint(1,3)),fl.Lowest(rng.randint(1,3)),fl.Proportional(),fl.Threshold(rng.choice(['>','>=','<','<=','==','!=']),round(rng.uniform(0,0.8),2))])
    rb=fl.RuleBlock('rb',conjunction=rng.choice(tn),disjunction=rng.choice(sn),implication=None if sugeno else rng.choice(tn),activation=act)
    hedges=['','','','very ','somewhat ','not ','seldom ','extremely ','not very ','very not ']
    rules=[]
    for _ in range(rng.randint(2,7)):
        k=rng.randint(1,nin)
        props=[f"{ins[i].name} is {rng.choice(hedges)}{rng.choice(ins[i].terms).name}" for i in rng.sample(range(nin),k)]
        ant=props[0]
        for p in props[1:]: ant+=f" {rng.choice(['and','or'])} {p}"
        cons=' and '.join(f"{o.name} is {rng.choice(['','','very ','not ','somewhat '])}{rng.choice(o.terms).name}" for o in outs)
        w=f" with {round(rng.uniform(0.2,1),2)}" if rng.random()<0.3 else ''
        rules.append(fl.Rule.create(f"if {ant} then {cons}{w}",e))
    rb.rules=rules
    e.rule_blocks=[rb]
    if rng.random()<0.3:
        rb2=fl.RuleBlock('rb2',conjunction=rng.choice(tn),disjunction=rng.choice(sn),implication=None if sugeno else rng.choice(tn),activation=fl.General())
        o=rng.choice(outs); i0=rng.randrange(nin)
        rb2.rules=[fl.Rule.create(f"if {ins[i0].name} is {rng.choice(ins[i0].terms).name} then {o.name} is {rng.choice(o.terms).name}",e)]
        e.rule_blocks=[rb,rb2]
    return e


def run(args, folder):
    """Draws, writes, evaluates and compares every seed of `args`; engines go to `folder`."""
    warnings.simplefilter("ignore")
    bad = 0
    for seed in range(args.seed, args.seed + args.n):
        rng = random.Random(seed)
        e = engine(rng, rng.random() < 0.35)
        text = fl.FllExporter().to_string(e)
        e = fl.FllImporter().from_string(text)
        path = os.path.join(folder, f"r{seed}.fll")
        with open(path, "w") as f:
            f.write(text)
        spread = lambda v: 0.1 * (v.maximum - v.minimum)
        pts = [[rng.uniform(v.minimum - spread(v), v.maximum + spread(v)) for v in e.input_variables]
               for _ in range(30)]
        expected = []
        for p in pts:
            for v, x in zip(e.input_variables, p):
                v.value = x
            e.process()
            expected.append([float(o.value) for o in e.output_variables])
        got = campaign.evaluate([args.bin, "eval", path, "--input", "-"],
                                ",".join(v.name for v in e.input_variables), pts)
        if isinstance(got, str):
            bad += 1
            print(seed, "refused:", got)
            continue
        worst, where = 0.0, None
        for i, (row, want) in enumerate(zip(got, expected)):
            for o, x in zip(e.output_variables, want):
                g = float(row[o.name])
                if math.isnan(x) and math.isnan(g):
                    continue
                d = math.inf if math.isnan(x) != math.isnan(g) else abs(g - x) / max(1.0, o.maximum - o.minimum)
                if d > worst:
                    worst, where = d, (i, o.name, type(o.defuzzifier).__name__, x, g)
        if worst > 1e-6:
            bad += 1
            print(seed, f"differs by {worst:.3g} of the range: row {where[0]}, {where[1]} ({where[2]}): "
                        f"pyfuzzylite {where[3]!r}, fuzzyc {where[4]!r}")
    print(f"{bad} of {args.n} engines differ or are refused")


if __name__ == "__main__":
    campaign.main(__doc__, run, 200, "engines")
