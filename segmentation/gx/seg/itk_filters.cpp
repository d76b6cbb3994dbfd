// The only translation unit that instantiates ITK filter templates (they compile slowly).
#include <itkImportImageFilter.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>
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

DistanceMap distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz) {
  using In = itk::Image<uint8_t, 3>;
  using Out = itk::Image<float, 3>;
  Out::Pointer img;
  {
    auto in = wrap<uint8_t>(mask.data(), nx, ny, nz);
    using F = itk::SignedMaurerDistanceMapImageFilter<In, Out>;
    auto f = F::New();
    f->SetInput(in);
    f->SetBackgroundValue(0);
    f->SetInsideIsPositive(true);
    f->SetSquaredDistance(false);
    f->SetUseImageSpacing(false);
    f->Update();
    img = f->GetOutput();
    img->DisconnectPipeline();
  }  // the filter and its intermediate images are freed here
  float* d = img->GetBufferPointer();
  const std::size_t n = std::size_t(nx) * ny * nz;
  // Signed map: inside positive distance to the boundary; background 0.
  for (std::size_t i = 0; i < n; ++i) d[i] = mask[i] ? std::max(0.0f, d[i]) : 0.0f;
  DistanceMap out;
  out.data = d;
  auto* holder = new Out::Pointer(img);
  out.keep = std::shared_ptr<void>(holder, [](void* p) { delete static_cast<Out::Pointer*>(p); });
  return out;
}

double smooth_threshold(const Volume& v, double sigma, const std::vector<uint8_t>& inside, double fixed,
                        std::vector<uint8_t>& mask) {
  using Img = itk::Image<float, 3>;
  const std::size_t plane = std::size_t(v.nx) * v.ny, n = v.size();
  Img::Pointer out;
  if (sigma > 0) out = gaussian_smoothed(v, sigma);
  const float* s = sigma > 0 ? out->GetBufferPointer() : v.data.data();  // --denoise 0: raw values
  double t = fixed;
  if (!std::isfinite(t)) {
    std::vector<float> sample;
    std::vector<uint8_t> none;
    const std::size_t step = std::max<std::size_t>(1, n / 4000000);
    for (std::size_t i = 0; i < n; i += step)
      if (inside[i % plane]) sample.push_back(s[i]);
    t = otsu_threshold(sample, none);
  }
  mask.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) mask[i] = inside[i % plane] && s[i] > t;
  return t;
}

}  // namespace gx::seg
