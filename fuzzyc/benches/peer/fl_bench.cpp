// Times fuzzylite's C++ engine (Debian libfuzzylite 6.0) on an FCL file over the conformance
// grid of docs/language.md §9 (floor(1024^(1/n)) points per input, last input fastest), with every
// integral defuzzifier at resolution 1000 like fuzzyc.
//
//   fl_bench FILE.fcl [--dump]     prints "ns_per_eval <n>" (or the outputs, one row per line)
//   fl_bench FILE.fcl --passes K   K passes over the grid, for callgrind instruction counts
#include <fl/Headers.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: fl_bench FILE.fcl [--dump]\n");
        return 2;
    }
    bool dump = argc > 2 && std::strcmp(argv[2], "--dump") == 0;
    fl::IntegralDefuzzifier::setDefaultResolution(1000);
    fl::Engine* engine;
    try {
        engine = fl::FclImporter().fromFile(argv[1]);
    } catch (std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", argv[1], e.what());
        return 1;
    }
    for (std::size_t i = 0; i < engine->numberOfOutputVariables(); ++i) {
        fl::Defuzzifier* d = engine->getOutputVariable(i)->getDefuzzifier();
        if (auto* id = dynamic_cast<fl::IntegralDefuzzifier*>(d)) id->setResolution(1000);
    }
    const std::size_t n = engine->numberOfInputVariables();
    const int points = (int)std::floor(std::pow(1024.0, 1.0 / (double)n) + 1e-9);
    std::size_t rows = 1;
    for (std::size_t k = 0; k < n; ++k) rows *= points;
    std::vector<double> grid(rows * n);
    std::vector<int> idx(n, 0);
    for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t k = 0; k < n; ++k) {
            fl::InputVariable* v = engine->getInputVariable(k);
            grid[r * n + k] = v->getMinimum() + idx[k] * (v->getMaximum() - v->getMinimum()) / (points - 1);
        }
        for (int k = (int)n - 1; k >= 0; --k) {
            if (++idx[k] < points) break;
            idx[k] = 0;
        }
    }
    auto pass = [&](bool print) {
        double sink = 0.0;
        for (std::size_t r = 0; r < rows; ++r) {
            for (std::size_t k = 0; k < n; ++k) engine->getInputVariable(k)->setValue(grid[r * n + k]);
            engine->process();
            for (std::size_t o = 0; o < engine->numberOfOutputVariables(); ++o) {
                double y = engine->getOutputVariable(o)->getValue();
                sink += y;
                if (print) std::printf(o + 1 < engine->numberOfOutputVariables() ? "%.17g " : "%.17g\n", y);
            }
        }
        return sink;
    };
    if (dump) {
        pass(true);
        return 0;
    }
    if (argc > 3 && std::strcmp(argv[2], "--passes") == 0) {
        double sink = 0.0;
        for (int i = 0, k = std::atoi(argv[3]); i < k; ++i) sink += pass(false);
        std::printf("rows %zu sink %g\n", rows, sink);
        return 0;
    }
    pass(false);  // warm-up
    int reps = 1;
    double sink = 0.0;
    for (;;) {
        auto t0 = std::chrono::steady_clock::now();
        for (int i = 0; i < reps; ++i) sink += pass(false);
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (s > 0.5 || reps > 1000) {
            std::printf("ns_per_eval %.1f\n", s * 1e9 / (double)(reps * rows));
            break;
        }
        reps *= 2;
    }
    std::fprintf(stderr, "(sink %g)\n", sink);
    delete engine;
    return 0;
}
