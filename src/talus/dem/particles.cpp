#include "talus/dem/particles.hpp"

#include "talus/backend/backend.hpp"
#include "talus/geometry/solid.hpp"

namespace talus::dem {

namespace {
template <class T>
void permute_one(std::vector<T>& v, const std::vector<std::int32_t>& order, std::vector<T>& scratch, int threads) {
    scratch.resize(v.size());
    backend::for_each(backend::Host{threads}, order.size(), backend::Gather<T>{v.data(), order.data(), scratch.data()});
    v.swap(scratch);
}

template <class F>
void for_each_array(Particles& p, F&& f) {
    f(p.position);
    f(p.velocity);
    f(p.angular_velocity);
    f(p.force);
    f(p.torque);
    f(p.initial_position);
    f(p.radius);
    f(p.mass);
    f(p.inertia);
    f(p.inv_mass);
    f(p.inv_inertia);
    f(p.path_length);
    f(p.friction);
    f(p.normal_stress);
    f(p.material);
    f(p.group);
    f(p.contact_class);
    f(p.fixed);
    f(p.id);
    f(p.body);
}
}  // namespace

void Particles::resize(std::size_t n) {
    body.resize(n, -1);  // first: a new particle is free (the zero below would make it clump 0's)
    for_each_array(*this, [n](auto& v) { v.resize(n); });
}

void Particles::set_solid(std::size_t i, Real r, Real density, int dimension, bool is_fixed) {
    const Real m = density * geometry::ball_volume(r, dimension);
    const Real I = (dimension == 2 ? 0.5 : 0.4) * m * r * r;
    radius[i] = r;
    mass[i] = m;
    inertia[i] = I;
    fixed[i] = is_fixed ? (fixed_translation | fixed_rotation) : fixed_none;
    set_inverse_inertia(i, m, I);
}

void Particles::permute(const std::vector<std::int32_t>& order, int threads) {
    std::vector<Vec3> s3;
    std::vector<Real> sr;
    std::vector<std::int32_t> si;
    std::vector<std::uint8_t> su;
    std::vector<std::int64_t> sl;
    for_each_array(*this, [&](auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_same_v<T, Vec3>)
            permute_one(v, order, s3, threads);
        else if constexpr (std::is_same_v<T, Real>)
            permute_one(v, order, sr, threads);
        else if constexpr (std::is_same_v<T, std::int32_t>)
            permute_one(v, order, si, threads);
        else if constexpr (std::is_same_v<T, std::uint8_t>)
            permute_one(v, order, su, threads);
        else
            permute_one(v, order, sl, threads);
    });
}

}  // namespace talus::dem
