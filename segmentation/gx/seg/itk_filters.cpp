// The only translation unit that instantiates ITK filter templates (they compile slowly).
#include <itkImportImageFilter.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>

#include <algorithm>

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

}  // namespace

void itk_smooth(Volume& v, double sigma) {
  if (!(sigma > 0)) return;
  using Img = itk::Image<float, 3>;
  auto in = wrap<float>(v.data.data(), v.nx, v.ny, v.nz);
  using F = itk::SmoothingRecursiveGaussianImageFilter<Img, Img>;
  auto f = F::New();
  f->SetInput(in);
  f->SetSigma(sigma);
  f->SetNormalizeAcrossScale(false);
  f->Update();
  const float* out = f->GetOutput()->GetBufferPointer();
  std::copy(out, out + v.size(), v.data.begin());
}

std::vector<float> distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz) {
  using In = itk::Image<uint8_t, 3>;
  using Out = itk::Image<float, 3>;
  auto in = wrap<uint8_t>(mask.data(), nx, ny, nz);
  using F = itk::SignedMaurerDistanceMapImageFilter<In, Out>;
  auto f = F::New();
  f->SetInput(in);
  f->SetBackgroundValue(0);
  f->SetInsideIsPositive(true);
  f->SetSquaredDistance(false);
  f->SetUseImageSpacing(false);
  f->Update();
  const float* d = f->GetOutput()->GetBufferPointer();
  std::vector<float> out(d, d + std::size_t(nx) * ny * nz);
  // Signed map: inside positive distance to the boundary; background 0.
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = mask[i] ? std::max(0.0f, out[i]) : 0.0f;
  return out;
}

}  // namespace gx::seg
