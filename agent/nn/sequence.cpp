#include "agent/nn/sequence.h"

#include <stdexcept>

namespace fsd::nn {

template <typename T>
Mat<T> concatTokens(const Mat<T>& a, const Layout& la, const Mat<T>& b, const Layout& lb,
                    Layout* out) {
  if (la.samples() != lb.samples() || a.rows() != b.rows())
    throw std::runtime_error("concatTokens: the two sequences differ in samples or features");
  Layout l;
  Mat<T> y(a.rows(), a.cols() + b.cols());
  for (int s = 0; s < la.samples(); ++s) {
    const int at = l.offsets.back();
    y.middleCols(at, la.length(s)) = a.middleCols(la.begin(s), la.length(s));
    y.middleCols(at + la.length(s), lb.length(s)) = b.middleCols(lb.begin(s), lb.length(s));
    l.offsets.push_back(at + la.length(s) + lb.length(s));
  }
  if (out) *out = l;
  return y;
}

template <typename T>
void concatTokensBackward(const Mat<T>& dy, const Layout& la, const Layout& lb, Mat<T>& da,
                          Mat<T>& db) {
  da.resize(dy.rows(), la.tokens());
  db.resize(dy.rows(), lb.tokens());
  int at = 0;
  for (int s = 0; s < la.samples(); ++s) {
    da.middleCols(la.begin(s), la.length(s)) = dy.middleCols(at, la.length(s));
    db.middleCols(lb.begin(s), lb.length(s)) = dy.middleCols(at + la.length(s), lb.length(s));
    at += la.length(s) + lb.length(s);
  }
}

template <typename T>
Mat<T> sliceTokens(const Mat<T>& x, const Layout& layout, int begin, int end, Layout* out) {
  const int n = end - begin;
  if (begin < 0 || n < 0) throw std::runtime_error("sliceTokens: bad range");
  Mat<T> y(x.rows(), Eigen::Index(n) * layout.samples());
  for (int s = 0; s < layout.samples(); ++s) {
    if (layout.length(s) < end) throw std::runtime_error("sliceTokens: a sample is too short");
    y.middleCols(s * n, n) = x.middleCols(layout.begin(s) + begin, n);
  }
  if (out) *out = Layout::uniform(layout.samples(), n);
  return y;
}

template <typename T>
Mat<T> sliceTokensBackward(const Mat<T>& dy, const Layout& layout, int begin, int end) {
  const int n = end - begin;
  Mat<T> dx = Mat<T>::Zero(dy.rows(), layout.tokens());
  for (int s = 0; s < layout.samples(); ++s)
    dx.middleCols(layout.begin(s) + begin, n) = dy.middleCols(s * n, n);
  return dx;
}

template <typename T>
Mat<T> meanPool(const Mat<T>& x, const Layout& layout) {
  Mat<T> y = Mat<T>::Zero(x.rows(), layout.samples());
  for (int s = 0; s < layout.samples(); ++s)
    if (layout.length(s) > 0)
      y.col(s) = x.middleCols(layout.begin(s), layout.length(s)).rowwise().mean();
  return y;
}

template <typename T>
Mat<T> meanPoolBackward(const Mat<T>& dy, const Layout& layout) {
  Mat<T> dx(dy.rows(), layout.tokens());
  for (int s = 0; s < layout.samples(); ++s)
    dx.middleCols(layout.begin(s), layout.length(s)).colwise() = dy.col(s) / T(layout.length(s));
  return dx;
}

#define FSD_NN_INSTANTIATE(T)                                                                 \
  template Mat<T> concatTokens<T>(const Mat<T>&, const Layout&, const Mat<T>&, const Layout&, \
                                  Layout*);                                                   \
  template void concatTokensBackward<T>(const Mat<T>&, const Layout&, const Layout&, Mat<T>&, \
                                        Mat<T>&);                                             \
  template Mat<T> sliceTokens<T>(const Mat<T>&, const Layout&, int, int, Layout*);            \
  template Mat<T> sliceTokensBackward<T>(const Mat<T>&, const Layout&, int, int);             \
  template Mat<T> meanPool<T>(const Mat<T>&, const Layout&);                                  \
  template Mat<T> meanPoolBackward<T>(const Mat<T>&, const Layout&);
FSD_NN_INSTANTIATE(float)
FSD_NN_INSTANTIATE(double)

}  // namespace fsd::nn
