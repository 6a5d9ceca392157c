#!/usr/bin/env python3
"""Random MATLAB `.fis` files, evaluated by Octave's fuzzy-logic-toolkit and by `fuzzyc eval`.

    apt install octave octave-fuzzy-logic-toolkit && cargo build --release -p fuzzyc
    python3 scripts/conformance/random_fis.py [--seed S] [--n N] [--keep DIR]

Each seed draws a file: Mamdani or Sugeno, 1-3 inputs, 1-2 outputs, every MF type the
toolkit reads (it refuses a non-integer `gbellmf` slope), `min`/`prod`, `max`/`probor`,
`max`/`sum`/`probor` aggregation, every defuzzifier, NOT, 0 ("any") and negated conclusions,
weights, AND and OR rules, and 20 points inside the input ranges (the toolkit refuses inputs
outside them). The toolkit evaluates each point with `evalfis(x, fis, 101)` (`probor` passed
as its `algebraic_sum`), fuzzyc under `--semantics octave`. Not compared: outputs whose
defuzzifier is `bisector` (the toolkit returns a sample index, docs/language.md §10) and
points where the toolkit stops with an error (a Sugeno output none of whose rules fired). A
maximum method can differ where the maximum is a plateau the two compute differently in the
last bit.
"""
import math, os, random, shutil, subprocess, sys

import campaign


OCTAVE = r"""
pkg load fuzzy-logic-toolkit
args = argv ();
folder = args{1}; s0 = str2num (args{2}); n = str2num (args{3});
for s = s0:s0+n-1
  try
    fis = readfis (sprintf ("%s/r%d.fis", folder, s));
  catch
    continue;
  end_try_catch
  for m = {"andMethod", "orMethod", "impMethod", "aggMethod"}
    if (strcmp (fis.(m{1}), "probor"))
      fis.(m{1}) = "algebraic_sum";
    endif
  endfor
  X = load (sprintf ("%s/r%d.in", folder, s));
  Y = nan (rows (X), numel (fis.output));
  for i = 1:rows (X)
    try
      Y(i, :) = evalfis (X(i, :), fis, 101);
    catch
    end_try_catch
  endfor
  fid = fopen (sprintf ("%s/r%d.out", folder, s), "w");
  for i = 1:rows (X)
    fprintf (fid, "%s\n", strjoin (arrayfun (@(v) sprintf ("%.17g", v), Y(i, :), "UniformOutput", false), " "));
  endfor
  fclose (fid);
endfor
"""

def mf(rng, name, lo, hi):
    w=hi-lo; a=sorted(round(rng.uniform(lo,hi),4) for _ in range(4)); c=round(rng.uniform(lo,hi),4); s=round(rng.uniform(0.05,0.4)*w,4)
    k=rng.choice(['trimf','trapmf','gaussmf','gauss2mf','gbellmf','sigmf','dsigmf','psigmf','pimf','smf','zmf'])
    if k=='trimf': p=a[:3]
    elif k=='trapmf': p=a
    elif k=='gaussmf': p=[s,c]
    elif k=='gauss2mf': p=[s,a[0],round(s*0.7,4),a[2]]
    elif k=='gbellmf': p=[s,rng.randint(1,4),c]
    elif k=='sigmf': p=[round(rng.choice([-1,1])*rng.uniform(2,30)/w,4),c]
    elif k=='dsigmf': p=[round(rng.uniform(2,30)/w,4),a[0],round(rng.uniform(2,30)/w,4),a[2]]
    elif k=='psigmf': p=[round(rng.uniform(2,30)/w,4),a[0],round(-rng.uniform(2,30)/w,4),a[2]]
    elif k=='pimf': p=a
    elif k=='smf': p=[a[0],a[2]]
    else: p=[a[0],a[2]]
    return f"MF{name}='m{name}':'{k}',[{' '.join(str(x) for x in p)}]"


def fis(rng, idx):
    """A random `.fis` text and its input points."""
    sugeno=rng.random()<0.35
    nin=rng.randint(1,3); nout=rng.randint(1,2)
    L=["[System]",f"Name='r{idx}'",f"Type='{'sugeno' if sugeno else 'mamdani'}'","Version=2.0",f"NumInputs={nin}",f"NumOutputs={nout}"]
    ins=[];outs=[]
    for i in range(nin):
        lo=round(rng.uniform(-10,5),3); hi=round(lo+rng.uniform(1,20),3); n=rng.randint(2,4)
        ins.append((lo,hi,n,[mf(rng,j+1,lo,hi) for j in range(n)]))
    for i in range(nout):
        lo=round(rng.uniform(-10,5),3); hi=round(lo+rng.uniform(1,20),3); n=rng.randint(2,4)
        if sugeno:
            m=[]
            for j in range(n):
                if rng.random()<0.6: m.append(f"MF{j+1}='m{j+1}':'constant',[{round(rng.uniform(lo,hi),3)}]")
                else: m.append(f"MF{j+1}='m{j+1}':'linear',[{' '.join(str(round(rng.uniform(-2,2),3)) for _ in range(nin+1))}]")
        else: m=[mf(rng,j+1,lo,hi) for j in range(n)]
        outs.append((lo,hi,n,m))
    rules=[]
    for _ in range(rng.randint(2,7)):
        ant=[]
        for (lo,hi,n,_) in ins:
            r=rng.random()
            ant.append(0 if r<0.2 and nin>1 else rng.choice([1,-1,1,1])*rng.randint(1,n))
        if all(a==0 for a in ant): ant[0]=1
        cons=[rng.randint(1,n) if (sugeno or rng.random()<0.9) else -rng.randint(1,n) for (lo,hi,n,_) in outs]
        if nout>1 and rng.random()<0.15: cons[rng.randrange(nout)]=0
        if all(c==0 for c in cons): cons[0]=1
        w=rng.choice([1,1,1,round(rng.uniform(0.2,1),2)])
        rules.append(f"{' '.join(str(a) for a in ant)}, {' '.join(str(c) for c in cons)} ({w}) : {rng.choice([1,2])}")
    L+= [f"NumMFs={','.join(str(n) for (_,_,n,_) in ins+outs)}" ] if False else []
    L+= [f"NumRules={len(rules)}",f"AndMethod='{rng.choice(['min','prod'])}'",f"OrMethod='{rng.choice(['max','probor'])}'",
         f"ImpMethod='{rng.choice(['min','prod'])}'",f"AggMethod='{rng.choice(['max','sum','probor'])}'",
         f"DefuzzMethod='{rng.choice(['wtaver','wtsum']) if sugeno else rng.choice(['centroid','bisector','mom','som','lom'])}'",""]
    for i,(lo,hi,n,m) in enumerate(ins):
        L+= [f"[Input{i+1}]",f"Name='in{i+1}'",f"Range=[{lo} {hi}]",f"NumMFs={n}"]+m+[""]
    for i,(lo,hi,n,m) in enumerate(outs):
        L+= [f"[Output{i+1}]",f"Name='out{i+1}'",f"Range=[{lo} {hi}]",f"NumMFs={n}"]+m+[""]
    L+= ["[Rules]"]+rules
    pts=[[round(rng.uniform(lo,hi),6) for (lo,hi,_,_) in ins] for _ in range(20)]
    return '\n'.join(L)+'\n', pts


def run(args, folder):
    """Writes every seed's file and points, has Octave evaluate them all, then fuzzyc."""
    if shutil.which("octave-cli") is None:
        sys.exit("random_fis.py needs GNU Octave: apt install octave octave-fuzzy-logic-toolkit")
    for s in range(args.seed, args.seed + args.n):
        text, pts = fis(random.Random(s), s)
        with open(os.path.join(folder, f"r{s}.fis"), "w") as f:
            f.write(text)
        with open(os.path.join(folder, f"r{s}.in"), "w") as f:
            f.write("\n".join(" ".join(repr(x) for x in p) for p in pts) + "\n")
    script = os.path.join(folder, "run_toolkit.m")
    with open(script, "w") as f:
        f.write(OCTAVE)
    subprocess.run(["octave-cli", "--no-gui", script, folder, str(args.seed), str(args.n)],
                   capture_output=True)
    bad = 0
    for s in range(args.seed, args.seed + args.n):
        base = os.path.join(folder, f"r{s}")
        if not os.path.exists(base + ".out"):
            print(s, "the toolkit did not read it")
            continue
        want = [[float(v) for v in l.split()] for l in open(base + ".out")]
        pts = [[float(v) for v in l.split()] for l in open(base + ".in")]
        text = open(base + ".fis").read()
        defuzz = text.split("DefuzzMethod='")[1].split("'")[0]
        if defuzz == "bisector":
            continue
        got = campaign.evaluate(
            [args.bin, "eval", base + ".fis", "--semantics", "octave", "--input", "-"],
            ",".join(f"in{i + 1}" for i in range(len(pts[0]))), pts)
        if isinstance(got, str):
            bad += 1
            print(s, "refused:", got)
            continue
        worst, where = 0.0, None
        for i, (row, w) in enumerate(zip(got, want)):
            for k, x in enumerate(w):
                if math.isnan(x):
                    continue
                g = float(row[f"out{k + 1}"])
                d = math.inf if math.isnan(g) else abs(g - x)
                if d > worst:
                    worst, where = d, (i, k + 1, x, g)
        if worst > 1e-6:
            bad += 1
            print(s, f"{defuzz}: differs by {worst:.3g}: row {where[0]}, out{where[1]}: "
                     f"toolkit {where[2]!r}, fuzzyc {where[3]!r}")
    print(f"{bad} of {args.n} files differ or are refused (bisector outputs not compared)")


if __name__ == "__main__":
    campaign.main(__doc__, run, 300, "files")
