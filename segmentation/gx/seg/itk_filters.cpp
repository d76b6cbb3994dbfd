// The only translation unit that instantiates ITK filter templates (they compile slowly).
#include <itkImportImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>

#include <algorithm>
#include <cmath>

#include "gx/seg/filters.hpp"

namespace gx::seg {
namespace {

template <typename T>
typename itk::Image<T, 3>::Pointer wrap(const T* data, int nx, int ny, int nz) {
  using Import = itk::ImportImageFilter<T, 3>;
  auto imp = Import::New();
  typename Import::SizeType size;
  size[0] = nx; size[1] = ny; size[2] = nz;
  typename Import::IndexType start;
  start.Fill(0);
  typename Import::RegionType region;
  region.SetIndex(start);
  region.SetSize(size);
  imp->SetRegion(region);
  imp->SetImportPointer(const_cast<T*>(data), std::size_t(nx) * ny * nz, false);
  imp->Update();
  typename itk::Image<T, 3>::Pointer img = imp->GetOutput();
  img->DisconnectPipeline();
  return img;
}

// Recursive-Gaussian smoothing (sigma in voxels) of a float volume into a new ITK image.
itk::Image<float, 3>::Pointer gaussian_smoothed(const Volume& v, double sigma) {
  using Img = itk::Image<float, 3>;
  using F = itk::SmoothingRecursiveGaussianImageFilter<Img, Img>;
  auto f = F::New();
  f->SetInput(wrap<float>(v.data.data(), v.nx, v.ny, v.nz));
  f->SetSigma(sigma);
  f->SetNormalizeAcrossScale(false);
  f->Update();
  Img::Pointer out = f->GetOutput();
  out->DisconnectPipeline();
  return out;
}

}  // namespace

void itk_smooth(Volume& v, double sigma) {
  if (!(sigma > 0)) return;
  const auto out = gaussian_smoothed(v, sigma);
  const float* o = out->GetBufferPointer();
  std::copy(o, o + v.size(), v.data.begin());
}

}  // namespace gx::seg
