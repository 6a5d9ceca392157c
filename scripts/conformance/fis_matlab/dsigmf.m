## MATLAB's dsigmf, shadowing the toolkit's for the matlab/ tables: the absolute difference
## of the two sigmoids, |1/(1 + e^(-a1 (x - c1))) - 1/(1 + e^(-a2 (x - c2)))| (fis.c and
## MATLAB's dsigmf.m). The toolkit's own clamps the difference to [0, 1] instead, which is
## what the octave/ tables keep.
function y = dsigmf (x, params)
  s1 = 1 ./ (1 + exp (-params(1) .* (x - params(2))));
  s2 = 1 ./ (1 + exp (-params(3) .* (x - params(4))));
  y = abs (s1 - s2);
endfunction
