## Checks fisc_sugeno.m (fis.c's Sugeno evaluation, written out) against the toolkit-made
## matlab/ tables of the Sugeno fixtures whose rules conclude every output, where the two
## methods must agree (tests/conformance/octave/PROVENANCE.md gives the figures):
##
##   cd <repo> && octave-cli --no-gui scripts/conformance/fis_matlab/check_fisc_sugeno.m
pkg load fuzzy-logic-toolkit
addpath (fullfile ("scripts", "conformance", "fis_matlab"));
root = fullfile ("tests", "conformance", "octave");
for name = {"sugeno_const", "sugeno_linear", "linear_tip_calculator", "cubic_approximator", ...
            "heart_disease_risk"}
  name = name{1};
  f = glob (fullfile (root, "fis", "*", [name ".fis"])){1};
  fis = readfis (f);
  T = dlmread (fullfile (root, "matlab", [name ".tsv"]), "\t", 1, 0);
  n = numel (fis.input);
  Y = fisc_sugeno (fis, T(:, 1:n));
  r = arrayfun (@(o) diff (o.range), fis.output);
  printf ("%s: max |fisc_sugeno - table| / range = %g\n", name, ...
          max (max (abs (Y - T(:, n+1:end)) ./ r)));
endfor
