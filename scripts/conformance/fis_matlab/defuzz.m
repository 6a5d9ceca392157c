## fuzzyc conformance (matlab tables): shadows the fuzzy-logic-toolkit's defuzz with MATLAB's
## classic evalfis C code (fis.c: defuzzCentroid, defuzzBisector, defuzzMeanOfMax,
## defuzzSmallestOfMax, defuzzLargestOfMax), and keeps wtaver / wtsum as the toolkit has them.
## The samples x are the toolkit's linspace(min, max, n), as fis.c's min + step*i.
function out = defuzz (x, y, method)
  n = numel (x);
  mid = (x(1) + x(end)) / 2;
  switch (method)
    case 'centroid'
      if (sum (y) == 0)
        out = mid;
      else
        out = sum (x .* y) / sum (y);
      endif
    case 'bisector'
      area = sum (y);
      if (area == 0)
        out = mid;
      else
        s = 0;
        for i = 1:n
          s = s + y(i);
          if (s >= area / 2)
            break;
          endif
        endfor
        out = x(i);
      endif
    case 'mom'
      out = mean (x(y == max (y)));
    case 'som'
      xs = x(y == max (y));
      [~, k] = min (abs (xs));
      out = xs(k);
    case 'lom'
      xs = x(y == max (y));
      [~, k] = max (abs (xs));
      out = xs(k);
    case 'wtaver'
      out = sum (y .* x) / sum (y);
    case 'wtsum'
      out = sum (y .* x);
    otherwise
      error ("defuzz: method %s", method);
  endswitch
endfunction
