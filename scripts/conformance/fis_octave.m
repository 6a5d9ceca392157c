## Regenerates tests/conformance/octave/{octave,matlab}/*.tsv from the .fis files in
## tests/conformance/octave/fis/{toolkit,own}/ with Octave's fuzzy-logic-toolkit.
##
##   cd <repo> && octave-cli --no-gui scripts/conformance/fis_octave.m
##
## Grid: n inputs, N = max(2, floor(400^(1/n))) points per input, x = min + i*(max-min)/(N-1),
## the last input fastest. Every value printed with %.17g.
##
## octave/: the toolkit's evalfis as shipped (101 points); where it stops with an error on a
##          row (a Sugeno output none of whose rules fired), that row's outputs are NaN.
## matlab/: the same with dsigmf and defuzz shadowed by scripts/conformance/fis_matlab/
##          (dsigmf.m: |s1 - s2| as fis.c; defuzz.m: fis.c's
##          centroid, bisector, mom, som, lom), a Sugeno system's AggMethod set to 'sum' (fis.c
##          ignores it), and NaN (nothing fired in a Sugeno system) replaced by the middle of the
##          output range (fis.c's fisEvaluate); except a Sugeno system with an output index 0
##          in some rule, evaluated by scripts/conformance/fis_matlab/fisc_sugeno.m instead
##          (fis.c's wtaver divides by every rule's firing strength).
## In both, the method name 'probor' is passed to the toolkit as 'algebraic_sum'.
pkg load fuzzy-logic-toolkit
root = pwd ();
out_root = fullfile (root, "tests", "conformance", "octave");
files = [glob(fullfile (out_root, "fis", "toolkit", "*.fis")); ...
         glob(fullfile (out_root, "fis", "own", "*.fis"))];
matlab_dir = fullfile (root, "scripts", "conformance", "fis_matlab");
for profile = {"octave", "matlab"}
  profile = profile{1};
  if (strcmp (profile, "matlab"))
    addpath (matlab_dir);
  endif
  mkdir (fullfile (out_root, profile));
  for k = 1:numel (files)
    f = files{k};
    [~, name] = fileparts (f);
    try
      fis = readfis (f);
    catch err
      printf ("%s: readfis failed: %s\n", name, err.message);
      continue;
    end_try_catch
    names = {"andMethod", "orMethod", "impMethod", "aggMethod"};
    for m = 1:numel (names)
      if (strcmp (fis.(names{m}), "probor"))
        fis.(names{m}) = "algebraic_sum";
      endif
    endfor
    if (strcmp (profile, "matlab") && strcmp (fis.type, "sugeno"))
      fis.aggMethod = "sum";
    endif
    n_in = numel (fis.input);
    n_out = numel (fis.output);
    N = max (2, floor (400 ^ (1 / n_in) + 1e-9));
    axes = cell (1, n_in);
    for j = 1:n_in
      r = fis.input(j).range;
      axes{j} = r(1) + (0:N-1) * (r(2) - r(1)) / (N - 1);
    endfor
    rows = N ^ n_in;
    X = zeros (rows, n_in);
    for i = 0:rows-1
      rest = i;
      for j = n_in:-1:1
        X(i+1, j) = axes{j}(mod (rest, N) + 1);
        rest = floor (rest / N);
      endfor
    endfor
    ## A Sugeno system whose rules leave an output out (index 0): fis.c's wtaver divides by the
    ## strengths of all rules, which no shadowed defuzz can see; its matlab/ table is made by
    ## fis_matlab/fisc_sugeno.m, written to mirror fis.c.
    zero_conclusion = strcmp (fis.type, "sugeno") ...
                      && any (arrayfun (@(r) any (fix (r.consequent) == 0), fis.rule));
    try
      if (strcmp (profile, "matlab") && zero_conclusion)
        Y = fisc_sugeno (fis, X);
      else
        Y = evalfis (X, fis, 101);
      endif
    catch err
      ## The toolkit stops on a row where no rule concluding a Sugeno output fired (its
      ## aggregated output is empty: "next_agg_output(1,_): out of bound"): row by row, NaN
      ## for the rows it cannot evaluate (the toolkit's wtaver would be 0/0 there).
      Y = nan (rows, n_out);
      failed = 0;
      for i = 1:rows
        try
          Y(i, :) = evalfis (X(i, :), fis, 101);
        catch
          failed += 1;
        end_try_catch
      endfor
      printf ("%s (%s): evalfis failed on %d of %d rows, written NaN: %s\n", name, profile, ...
              failed, rows, err.message);
      if (failed == rows)
        continue;
      endif
    end_try_catch
    if (strcmp (profile, "matlab"))
      for o = 1:n_out
        r = fis.output(o).range;
        Y(isnan (Y(:, o)), o) = (r(1) + r(2)) / 2;
      endfor
    endif
    fid = fopen (fullfile (out_root, profile, [name ".tsv"]), "w");
    head = {};
    for j = 1:n_in
      head{end+1} = fis.input(j).name;
    endfor
    for o = 1:n_out
      head{end+1} = fis.output(o).name;
    endfor
    fprintf (fid, "%s\n", strjoin (head, "\t"));
    for i = 1:rows
      fprintf (fid, "%s\n", strjoin (arrayfun (@(v) sprintf ("%.17g", v), [X(i, :) Y(i, :)], ...
                                               "UniformOutput", false), "\t"));
    endfor
    fclose (fid);
    printf ("%s (%s): %d rows\n", name, profile, rows);
  endfor
endfor
