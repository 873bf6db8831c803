// One program (against include/), built by every toolchain the portability test finds (g++ and libstdc++ as the main
// build; clang++ and libc++ in C++17 and C++20): it parses and formats numbers, reads and writes an
// OBJ, stylizes the built-in human with its own skeleton and prints what it got. run.cmake checks
// that the outputs agree to rounding.
#include "chibi/chibi.hpp"
#include "chibi/samples/samples.hpp"

#include <clocale>
#include <cstdio>
#include <string>

int main() {
  std::setlocale(LC_ALL, "");  // whatever the locale, chibi's numbers must not change
  // numbers: exact round trips and the edge cases of the parser
  const char* texts[] = {"0.1", "-2.5e-3", "+7", "123456789012345678", "1e308", "4.9406564584124654e-324"};
  for (int k = 0; k < 6; ++k) {
    double x = 0;
    float f = 0;
    if (!chibi::io::parse_number(texts[k], x)) return 1;
    const bool fits_float = k < 4;  // 1e308 and the smallest double are out of a float's range
    if (chibi::io::parse_number(texts[k], f) != fits_float) return 1;
    std::printf("number %s -> %s / %s\n", texts[k], chibi::io::format_number(x).c_str(),
                fits_float ? chibi::io::format_number(f).c_str() : "-");
  }
  double bad = 0;
  if (chibi::io::parse_number("1,5", bad) || chibi::io::parse_number("0x10", bad) ||
      chibi::io::parse_number("nan", bad))
    return 2;
  // a mesh through OBJ text and back
  const auto s = chibi::samples::human<double>();
  const std::string obj = chibi::io::write_obj_string(chibi::io::make_mesh_file(s.mesh.V, s.mesh.F));
  const auto back = chibi::io::read_obj_string(obj, "mem");
  if ((back.V - s.mesh.V).cwiseAbs().maxCoeff() != 0.0) return 3;
  // the whole method
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  p.solver = chibi::SolverKind::direct;
  const auto r = chibi::stylize(s.mesh, s.skeleton, p);
  std::printf("stylize %zu %.9g %.9g %.9g %.9g\n", static_cast<std::size_t>(r.V.rows()), r.V.col(0).sum(),
              r.V.col(1).sum(), r.V.col(2).sum(), r.V.col(1).maxCoeff());
  return 0;
}
