#pragma once
// Numbers as text, the one place the project's files get their digits from.

#include <string>

namespace dmu::common {

// The shortest text that reads back to the same double (std::to_chars without a precision):
// trajectory.csv, view.csv, the journal's exports and operator recordings write
// exact figures, so that identical runs write identical bytes and a file read back is the run.
// Non-finite values come out as to_chars writes them ("inf", "-inf", "nan", "-nan").
std::string shortest(double v);
// The same, appended: rows of thousands of figures without a string per figure.
void append_shortest(std::string& out, double v);

// printf's "%.*f" (as an ostream with std::fixed and that precision writes it): figures for
// people, a fixed number of decimals. No special case: "-0.0", "nan" and "inf" as printf.
std::string fixed(double v, int decimals);

}  // namespace dmu::common
