## fuzzyc conformance (matlab tables): a Sugeno system evaluated as MATLAB's classic C
## fis.c evaluates it (fisComputeFiringStrength, fisEvaluate), written out here because the
## toolkit's evalfis cannot be made to do it by shadowing defuzz: fis.c divides each output's
## wtaver by the firing strengths of *all* rules (`total_w`, one sum for the whole system), a
## rule whose index for that output is 0 adding its strength with z = 0; the toolkit divides
## by the rules concluding that output only. Used for the Sugeno systems whose rules leave an
## output out (index 0); scripts/conformance/fis_octave.m calls it.
##
## Per row, as fis.c: each input index k > 0 is mu_k(x), -k is 1 - mu_k(x), 0 is 1 in an AND
## rule and 0 in an OR rule; the rule's strength is AndMethod (min, prod) or OrMethod (max,
## probor) over every input, times its weight; total_w = the sum over all rules; total_w == 0
## gives the middle of each output's range; else each output is sum(w .* z) / total_w
## (wtaver) or sum(w .* z) (wtsum), z = 0 where the rule's index for the output is 0, else
## the constant or linear MF's value. The MF values come from the toolkit's evalmf (the same
## formulas as fis.c's for the built-in MFs). fis.c reads rule indices as integers: no hedges.
function Y = fisc_sugeno (fis, X)
  n_in = numel (fis.input);
  n_out = numel (fis.output);
  n_rules = numel (fis.rule);
  Y = zeros (rows (X), n_out);
  for row = 1:rows (X)
    x = X(row, :);
    w = zeros (1, n_rules);
    for r = 1:n_rules
      rule = fis.rule(r);
      is_and = rule.connection == 1;
      mus = zeros (1, n_in);
      for j = 1:n_in
        k = fix (rule.antecedent(j));
        if (k > 0)
          mf = fis.input(j).mf(k);
          mus(j) = evalmf (x(j), mf.params, mf.type);
        elseif (k < 0)
          mf = fis.input(j).mf(-k);
          mus(j) = 1 - evalmf (x(j), mf.params, mf.type);
        elseif (is_and)
          mus(j) = 1;
        else
          mus(j) = 0;
        endif
      endfor
      if (is_and)
        op = fis.andMethod;
      else
        op = fis.orMethod;
      endif
      ## fisArrayOperation: fold left to right.
      s = mus(1);
      for j = 2:n_in
        switch (op)
          case "min"
            s = min (s, mus(j));
          case "prod"
            s = s * mus(j);
          case "max"
            s = max (s, mus(j));
          case {"probor", "algebraic_sum"}
            s = s + mus(j) - s * mus(j);
          otherwise
            error ("fisc_sugeno: method %s", op);
        endswitch
      endfor
      w(r) = rule.weight * s;
    endfor
    total_w = sum (w);
    for o = 1:n_out
      range = fis.output(o).range;
      if (total_w == 0)
        Y(row, o) = (range(1) + range(2)) / 2;
        continue;
      endif
      total_wf = 0;
      for r = 1:n_rules
        k = fix (fis.rule(r).consequent(o));
        if (k == 0)
          z = 0;
        else
          mf = fis.output(o).mf(k);
          p = mf.params;
          if (strcmp (mf.type, "constant"))
            z = p(1);
          else
            z = sum (p(1:n_in) .* x) + p(n_in + 1);
          endif
        endif
        total_wf = total_wf + w(r) * z;
      endfor
      if (strcmp (fis.defuzzMethod, "wtaver"))
        Y(row, o) = total_wf / total_w;
      else
        Y(row, o) = total_wf;
      endif
    endfor
  endfor
endfunction
