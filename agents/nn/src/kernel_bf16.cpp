// The bf16 kernel's products on oneDNN (Debian libdnnl-dev): matmul with bf16 source and weights,
// fp32 accumulation and an fp32 destination. Compiled only when CMake finds oneDNN.
//
// Per thread and (padded) shape, created at the first product of that shape: the matmul primitive
// and its memory objects; per thread, buffers for the bf16 copies of the inputs and a scratchpad
// of our own (scratchpad_mode::user), so a product after the first of its shape maps no memory. oneDNN still allocates a few small objects
// per call inside dnnl_primitive_execute (its argument map and execution context; see
// agents/nn/README.md and tests/dqn/test_no_alloc.cpp).
//
// Threads: Debian's libdnnl is built with OpenMP. The update already runs one shard per thread,
// so every thread that calls in sets its own OpenMP thread count to 1 before its first primitive
// (OpenMP's nthreads is per thread; oneDNN reads it when it creates and runs a primitive), and
// oneDNN runs each product inline on the calling thread: deterministic, no second pool.
#include "bf16.hpp"
#include "update_products.hpp"

#include <dnnl.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

extern "C" void omp_set_num_threads(int);  // libgomp (what Debian's libdnnl uses)

namespace pendulum::nn::detail {
namespace {

// fp32 -> bf16, round to nearest even (what vcvtneps2bf16 does); NaN stays NaN.
inline std::uint16_t to_bf16(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  if ((u & 0x7fffffffu) > 0x7f800000u) return std::uint16_t((u >> 16) | 0x40u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return std::uint16_t(u >> 16);
}

// A rows x cols column-major block (leading dimension ld) into a packed bf16 copy of
// rows_p x cols_p (>= rows x cols), the padding zero.
void pack(const float* src, int rows, int cols, int ld, int rows_p, int cols_p, std::uint16_t* dst) {
  for (int j = 0; j < cols; ++j) {
    const float* __restrict s = src + std::size_t(j) * ld;
    std::uint16_t* __restrict d = dst + std::size_t(j) * rows_p;
    for (int i = 0; i < rows; ++i) d[i] = to_bf16(s[i]);
    for (int i = rows; i < rows_p; ++i) d[i] = 0;
  }
  std::fill(dst + std::size_t(cols) * rows_p, dst + std::size_t(cols_p) * rows_p, std::uint16_t(0));
}

// Dimensions are rounded up to a multiple of this, the operands padded with zeros (which add
// exactly nothing): the target cache's forward pass runs on a different number of columns at
// nearly every update, and one primitive per exact size would mean a primitive creation (and its
// allocations) in most training steps. With padding: at most 1024 / 32 primitives per product.
constexpr int kPad = 32;
int padded(int x) { return (x + kPad - 1) / kPad * kPad; }

const dnnl::engine& engine() {
  static const dnnl::engine e(dnnl::engine::kind::cpu, 0);
  return e;
}

struct Key {
  bool ta, tb;
  int m, n, k;  // padded
  int ldc;      // of the destination oneDNN writes (the caller's C, or the padded buffer)
  bool direct;  // oneDNN writes the caller's C (m and n need no padding)
  bool accumulate;
  bool operator==(const Key&) const = default;
};

// One product shape on one thread. Column-major C = op(A) op(B) is row-major
// Cᵀ (n x m) = op(B)ᵀ (n x k) · op(A)ᵀ (k x m): oneDNN's src is B's copy, its weights A's copy, both
// described with the strides of the packed column-major copies (transposes are strides only).
// The data handles are set at every call (the buffers belong to the thread and may grow).
struct Product {
  Key key;
  dnnl::matmul prim;
  dnnl::memory src, wei, dst, pad;
  std::size_t scratch_bytes = 0;
  std::string impl;

  explicit Product(const Key& k) : key(k) {
    using dt = dnnl::memory::data_type;
    using dims = dnnl::memory::dims;
    const dnnl::memory::dim M = k.m, N = k.n, K = k.k;
    const dnnl::memory::dim lda = k.ta ? K : M;  // rows of A's packed copy
    const dnnl::memory::dim ldb = k.tb ? N : K;  // rows of B's packed copy
    // op(B)ᵀ(j, p) = op(B)(p, j): B(p, j) at p + j ldb, or (tb) B(j, p) at j + p ldb.
    const dnnl::memory::desc src_md(dims{N, K}, dt::bf16, k.tb ? dims{1, ldb} : dims{ldb, 1});
    // op(A)ᵀ(p, i) = op(A)(i, p): A(i, p) at i + p lda, or (ta) A(p, i) at p + i lda.
    const dnnl::memory::desc wei_md(dims{K, M}, dt::bf16, k.ta ? dims{1, lda} : dims{lda, 1});
    const dnnl::memory::desc dst_md(dims{N, M}, dt::f32, dims{k.ldc, 1});
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    if (k.accumulate) {
      dnnl::post_ops ops;
      ops.append_sum(1.0f);
      attr.set_post_ops(ops);
    }
    const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(src_md, wei_md, dst_md), attr, engine());
    impl = pd.impl_info_str();
    scratch_bytes = pd.scratchpad_desc().get_size();
    prim = dnnl::matmul(pd);
    src = dnnl::memory(src_md, engine(), DNNL_MEMORY_NONE);
    wei = dnnl::memory(wei_md, engine(), DNNL_MEMORY_NONE);
    dst = dnnl::memory(dst_md, engine(), DNNL_MEMORY_NONE);
    pad = dnnl::memory(pd.scratchpad_desc(), engine(), DNNL_MEMORY_NONE);
  }
};

// Per thread: its stream, its primitives, and the buffers all of them share (sized to the largest
// product seen; they grow only when a product of a new, larger shape is created).
struct ThreadState {
  std::unique_ptr<dnnl::stream> stream;
  std::vector<std::unique_ptr<Product>> products;
  std::vector<std::uint16_t> a16, b16;
  std::vector<float> c32;
  std::vector<std::uint8_t> scratch;
  Product& get(const Key& key) {
    for (auto& p : products)
      if (p->key == key) return *p;
    if (!stream) {
      omp_set_num_threads(1);
      stream = std::make_unique<dnnl::stream>(engine());
    }
    products.push_back(std::make_unique<Product>(key));
    Product& p = *products.back();
    auto grow = [](auto& v, std::size_t size) {
      if (v.size() < size) v.resize(size);
    };
    grow(a16, std::size_t(key.m) * key.k);
    grow(b16, std::size_t(key.k) * key.n);
    if (!key.direct) grow(c32, std::size_t(key.m) * key.n);
    grow(scratch, std::max<std::size_t>(p.scratch_bytes, 64));
    return p;
  }
};

ThreadState& thread_state() {
  thread_local ThreadState state;
  return state;
}

void run(bool ta, bool tb, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
         float beta, float* c, int ldc, std::string* impl) {
  ThreadState& ts = thread_state();
  const int mp = padded(m), np = padded(n), kp = padded(k);
  const bool direct = mp == m && np == n;
  Product& p = ts.get(Key{ta, tb, mp, np, kp, direct ? ldc : mp, direct, beta != 0.0f});
  if (impl) *impl = p.impl;
  pack(a, ta ? k : m, ta ? m : k, lda, ta ? kp : mp, ta ? mp : kp, ts.a16.data());
  pack(b, tb ? n : k, tb ? k : n, ldb, tb ? np : kp, tb ? kp : np, ts.b16.data());
  float* out = c;
  if (!direct) {
    out = ts.c32.data();
    if (beta != 0.0f)
      for (int j = 0; j < n; ++j) std::copy(c + std::size_t(j) * ldc, c + std::size_t(j) * ldc + m, out + std::size_t(j) * mp);
  }
  p.src.set_data_handle(ts.b16.data());
  p.wei.set_data_handle(ts.a16.data());
  p.dst.set_data_handle(out);
  p.pad.set_data_handle(ts.scratch.data());
  // The C API with a fixed argument array (the C++ one builds an unordered_map per call).
  const dnnl_exec_arg_t args[4] = {{DNNL_ARG_SRC, p.src.get()},
                                   {DNNL_ARG_WEIGHTS, p.wei.get()},
                                   {DNNL_ARG_DST, p.dst.get()},
                                   {DNNL_ARG_SCRATCHPAD, p.pad.get()}};
  dnnl::error::wrap_c_api(dnnl_primitive_execute(p.prim.get(), ts.stream->get(), 4, args),
                          "oneDNN matmul failed");
  // The CPU engine's stream runs in order on this thread; wait() is a no-op for it, kept for form.
  ts.stream->wait();
  if (!direct)
    for (int j = 0; j < n; ++j) std::copy(out + std::size_t(j) * mp, out + std::size_t(j) * mp + m, c + std::size_t(j) * ldc);
}

std::string isa_name(dnnl::cpu_isa isa) {
  switch (isa) {
    case dnnl::cpu_isa::all: return "all";
    case dnnl::cpu_isa::sse41: return "sse41";
    case dnnl::cpu_isa::avx: return "avx";
    case dnnl::cpu_isa::avx2: return "avx2";
    case dnnl::cpu_isa::avx512_core: return "avx512_core";
    case dnnl::cpu_isa::avx512_core_vnni: return "avx512_core_vnni";
    case dnnl::cpu_isa::avx512_core_bf16: return "avx512_core_bf16";
    case dnnl::cpu_isa::avx512_core_amx: return "avx512_core_amx";
    case dnnl::cpu_isa::avx2_vnni: return "avx2_vnni";
    default: return "isa " + std::to_string(int(isa));
  }
}

// The update's products (update_products.hpp) at a ragged and a full shard,
// against a double-precision product of the same bf16-rounded inputs: that differs from oneDNN's
// only by fp32 accumulation (~1e-6 relative), so a wrong transpose or stride fails it by far.
std::string products_disagree(std::string* impl) {
  auto rounded = [](float f) {
    const std::uint32_t u = std::uint32_t(to_bf16(f)) << 16;
    float r;
    std::memcpy(&r, &u, 4);
    return r;
  };
  std::string problem;
  detail::for_each_update_product([&](const detail::UpdateProduct& c) {
    std::vector<float> out(std::size_t(c.m) * c.n, 0.5f);
    std::string used;
    run(c.ta, c.tb, c.m, c.n, c.k, c.a, c.lda, c.b, c.ldb, c.beta, out.data(), c.m, &used);
    if (c.batch == 512 && c.beta == 0.0f)
      *impl += std::string(impl->empty() ? "" : ", ") + (c.ta ? "W^T*D " : c.tb ? "dW=D*X^T " : "W*X ") + used;
    double worst = 0.0, scale = 0.0;
    for (int j = 0; j < c.n; ++j)
      for (int i = 0; i < c.m; ++i) {
        double ref = c.beta * 0.5;
        for (int p = 0; p < c.k; ++p) {
          const float av = c.ta ? c.a[i * std::size_t(c.lda) + p] : c.a[p * std::size_t(c.lda) + i];
          const float bv = c.tb ? c.b[p * std::size_t(c.ldb) + j] : c.b[j * std::size_t(c.ldb) + p];
          ref += double(rounded(av)) * double(rounded(bv));
        }
        worst = std::max(worst, std::abs(ref - double(out[std::size_t(j) * c.m + i])));
        scale = std::max(scale, std::abs(ref));
      }
    if (worst / (1.0 + scale) < 1e-5) return true;
    problem = "oneDNN's bf16 product " + std::to_string(c.m) + "x" + std::to_string(c.n) + "x" +
              std::to_string(c.k) + (c.ta ? " A^T" : "") + (c.tb ? " B^T" : "") +
              " disagrees with the reference (relative gap " + std::to_string(worst / (1.0 + scale)) + ")";
    return false;
  });
  return problem;
}

}  // namespace

const Bf16Status& bf16_status() {
  static const Bf16Status status = [] {
    Bf16Status st;
    st.linked = true;
    const dnnl_version_t* v = dnnl_version();
    st.version = std::to_string(v->major) + "." + std::to_string(v->minor) + "." + std::to_string(v->patch);
    st.cpu_runtime = v->cpu_runtime == DNNL_RUNTIME_OMP ? "OpenMP"
                     : v->cpu_runtime == DNNL_RUNTIME_TBB ? "TBB"
                     : v->cpu_runtime == DNNL_RUNTIME_SEQ ? "sequential"
                                                          : "runtime " + std::to_string(v->cpu_runtime);
    const dnnl::cpu_isa isa = dnnl::get_effective_cpu_isa();
    st.isa = isa_name(isa);
    const unsigned need = unsigned(dnnl::cpu_isa::avx512_core_bf16);
    if ((unsigned(isa) & need) != need) {
      st.reason = "oneDNN runs " + st.isa + " on this CPU, not avx512_core_bf16 (no native bf16 "
                  "dot products: the CPU lacks AVX512_BF16, or ONEDNN_MAX_CPU_ISA caps it)";
      return st;
    }
    try {
      st.reason = products_disagree(&st.implementation);
    } catch (const std::exception& e) {
      st.reason = std::string("oneDNN failed: ") + e.what();
    }
    st.ok = st.reason.empty();
    return st;
  }();
  return status;
}

void bf16_gemm(bool ta, bool tb, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
               float beta, float* c, int ldc) {
  run(ta, tb, m, n, k, a, lda, b, ldb, beta, c, ldc, nullptr);
}

}  // namespace pendulum::nn::detail
