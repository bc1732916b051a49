#pragma once
// The contact models a scenario can name, in one list. A model is one header: its scenario
// `name`, TALUS_HD springs(params, overlap, ri, rj) (the springs of a contact at this overlap,
// which the one spring-dashpot-slider evaluator uses), and mix(a, b, params) (a class pair's
// constants from its two materials). Its tag is its index here: ContactParams::model. The
// passes dispatch on the tag (contact_springs), never on a name; the scenario's choices, the
// parser and the resolved file read this list.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "talus/core/hd.hpp"
#include "talus/dem/contact_params.hpp"
#include "talus/dem/hertz_contact.hpp"
#include "talus/dem/linear_contact.hpp"

namespace talus::dem {

template <class... Models>
struct ContactModelList {};
using ContactModels = ContactModelList<LinearContact, HertzMindlinContact>;

namespace detail {
template <class First, class... Rest>
TALUS_HD TALUS_INLINE Springs springs_of(int tag, const ContactParams& p, Real overlap, Real ri, Real rj, ContactModelList<First, Rest...>) {
    if constexpr (sizeof...(Rest) == 0) {
        return First::springs(p, overlap, ri, rj);
    } else {
        if (tag == 0) [[likely]]
            return First::springs(p, overlap, ri, rj);
        return springs_of(tag - 1, p, overlap, ri, rj, ContactModelList<Rest...>{});
    }
}
}  // namespace detail

/// The springs of a contact at this overlap between bodies of radii ri and rj [m] (rj = 0: a
/// wall, of infinite radius), by its pair's model. A model that needs the effective radius
/// computes it (a linear pair pays no division for it).
TALUS_HD TALUS_INLINE Springs contact_springs(const ContactParams& p, Real overlap, Real ri, Real rj) {
    return detail::springs_of(p.model, p, overlap, ri, rj, ContactModels{});
}

/// f(Model{}, tag) for every model of the list, in order.
template <class F>
void for_each_contact_model(F&& f) {
    [&]<class... Models>(ContactModelList<Models...>) {
        std::uint8_t tag = 0;
        (f(Models{}, tag++), ...);
    }(ContactModels{});
}

/// The models' scenario names, in tag order.
inline std::vector<std::string> contact_model_names() {
    std::vector<std::string> names;
    for_each_contact_model([&](auto model, std::uint8_t) { names.emplace_back(decltype(model)::name); });
    return names;
}
/// The tag of the model of this name; nullopt for a name that is none.
inline std::optional<std::uint8_t> contact_model_tag(std::string_view name) {
    std::optional<std::uint8_t> tag;
    for_each_contact_model([&](auto model, std::uint8_t t) {
        if (decltype(model)::name == name) tag = t;
    });
    return tag;
}
/// A class pair's elastic constants from its materials', by the pair's model (p.model).
inline void mix_elastic(const ElasticConstants& a, const ElasticConstants& b, ContactParams& p) {
    for_each_contact_model([&](auto model, std::uint8_t t) {
        if (t == p.model) decltype(model)::mix(a, b, p);
    });
}

}  // namespace talus::dem
