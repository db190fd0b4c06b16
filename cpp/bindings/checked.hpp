#pragma once
// Bindings whose bad arguments raise vgc.InvalidInputError naming the argument. On its own,
// pybind11 raises a bare TypeError when no overload accepts the arguments, and lets numpy turn
// strings, booleans and complex numbers into floats (by parsing or dropping the imaginary part).
//
// `Module` and `Class` stand in for py::module_ and py::class_. Every function, method,
// constructor and property setter they define gets
// - the NumericArguments check before each call: array arguments, and arrays and scalars inside
//   list or tuple arguments (two levels deep), must be integers or floats;
// - a last overload that pybind11 reaches only when no other overload converts the arguments,
//   which raises InvalidInput naming the first argument that does not convert and what it expects.

#include <pybind11/gil_safe_call_once.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <array>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "vgc/errors.hpp"

namespace vgc::bindings {

namespace py = pybind11;

/// The binding attribute behind the numeric check (see process_attribute<NumericArguments>).
struct NumericArguments {};

/// The fallback overload's first parameter: it takes any value, but only in pybind11's second
/// (converting) pass, after every typed overload has been tried with conversions too.
struct AnyArgument {
  py::object value;
};

/// The default of AnyArgument when the call gives no positional argument.
inline py::object unsetArgument() {
  static const py::handle sentinel = py::dict().release();  // never freed: outlives the interpreter's teardown
  return py::reinterpret_borrow<py::object>(sentinel);
}

inline std::string article(const std::string& noun) {
  return std::string(std::strchr("aeiouAEIOU", noun.front()) ? "an " : "a ") + noun;
}

inline std::string typeName(PyTypeObject* type) {
  const std::string name = type->tp_name;
  return name.substr(name.rfind('.') + 1);
}

/// What a Python value is, for error messages: "a str", "an array of <U3 with shape (8,)".
inline std::string describe(py::handle value) {
  if (py::isinstance<py::array>(value)) {
    const auto array = py::reinterpret_borrow<py::array>(value);
    std::string shape;
    for (py::ssize_t d = 0; d < array.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(array.shape(d));
    if (array.ndim() == 1) shape += ",";
    return "an array of " + std::string(py::str(array.dtype())) + " with shape (" + shape + ")";
  }
  if (value.is_none()) return "None";
  return article(typeName(Py_TYPE(value.ptr())));
}

/// The first value numpy would convert to a float without being a number: an array that holds no
/// integers or floats, or inside a list or tuple (`depth` > 0) a string, bytes, bool or complex, or
/// a numpy scalar that is no integer or float (np.bool_, np.complex64, np.datetime64, ...). Top-level
/// scalars are the type casters' business (a string argument may well be a name).
inline py::handle firstNonNumber(py::handle value, int depth = 0) {
  if (py::isinstance<py::array>(value)) {
    const char kind = py::reinterpret_borrow<py::array>(value).dtype().kind();
    return kind == 'i' || kind == 'u' || kind == 'f' ? py::handle() : value;
  }
  if ((PyList_Check(value.ptr()) || PyTuple_Check(value.ptr())) && depth < 2) {
    for (py::handle item : value) {
      if (py::handle bad = firstNonNumber(item, depth + 1)) return bad;
    }
    return py::handle();
  }
  PyObject* const item = value.ptr();
  if (depth == 0 || PyFloat_CheckExact(item) || PyLong_CheckExact(item)) return py::handle();
  if (PyUnicode_Check(item) || PyBytes_Check(item) || PyBool_Check(item) || PyComplex_Check(item)) return value;
  if (PyFloat_Check(item) || PyLong_Check(item)) return py::handle();  // np.float64, an IntEnum
  // numpy's abstract scalar types, looked up once (the import may let another thread run: a plain
  // static could deadlock on it) and kept for the process.
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<std::array<py::object, 4>> numpy_types;
  const auto& [scalar, integer, floating, duration] =
      numpy_types
          .call_once_and_store_result([] {
            const py::module_ numpy = py::module_::import("numpy");
            return std::array<py::object, 4>{numpy.attr("generic"), numpy.attr("integer"), numpy.attr("floating"),
                                             numpy.attr("timedelta64")};
          })
          .get_stored();
  auto isa = [item](const py::object& type) {
    const int answer = PyObject_IsInstance(item, type.ptr());
    if (answer < 0) PyErr_Clear();  // an __instancecheck__ that raised: not of the type
    return answer == 1;
  };
  // np.timedelta64 is one of numpy's integers, yet a time.
  return isa(scalar) && (isa(duration) || !(isa(integer) || isa(floating))) ? value : py::handle();
}

/// "Class.method", "Class" for constructors, or the function's name.
inline std::string functionName(const py::detail::function_record& record) {
  const std::string name = record.name;
  if (!record.is_method || !record.scope) return name;
  const std::string scope = py::str(record.scope.attr("__name__"));
  return name == "__init__" ? scope : scope + "." + name;
}

}  // namespace vgc::bindings

namespace pybind11::detail {

template <>
struct type_caster<vgc::bindings::AnyArgument> {
  PYBIND11_TYPE_CASTER(vgc::bindings::AnyArgument, const_name("object"));

  bool load(handle source, bool convert) {
    if (!convert) return false;
    value.value = reinterpret_borrow<object>(source);
    return true;
  }
  static handle cast(const vgc::bindings::AnyArgument& argument, return_value_policy, handle) {
    return argument.value.inc_ref();
  }
};

/// Python's bool is an int, so pybind11 would pass True as 1 (or 1.0) to a number parameter or
/// field: `max_iterations = True` would mean one iteration. These casters refuse bools (Python's
/// and numpy's) and convert the rest as pybind11 does, through a wider type and a range check.
template <typename T, typename Wide>
struct NumberWithoutBool {
  PYBIND11_TYPE_CASTER(T, make_caster<Wide>::name);

  bool load(handle source, bool convert) {
    const char* type = Py_TYPE(source.ptr())->tp_name;  // every number argument passes here: no allocation
    if (PyBool_Check(source.ptr()) || std::strcmp(type, "numpy.bool") == 0 || std::strcmp(type, "numpy.bool_") == 0) {
      return false;
    }
    make_caster<Wide> wide;
    if (!wide.load(source, convert)) return false;
    const Wide number = cast_op<Wide>(wide);
    if constexpr (std::is_integral_v<T>) {
      if (number < std::numeric_limits<T>::lowest() || number > std::numeric_limits<T>::max()) return false;
    }
    value = static_cast<T>(number);
    return true;
  }
  static handle cast(T number, return_value_policy policy, handle parent) {
    return make_caster<Wide>::cast(static_cast<Wide>(number), policy, parent);
  }
};

template <>
struct type_caster<int> : NumberWithoutBool<int, long long> {};
template <>
struct type_caster<unsigned int> : NumberWithoutBool<unsigned int, unsigned long long> {};
template <>
struct type_caster<unsigned long> : NumberWithoutBool<unsigned long, unsigned long long> {};  // std::uint64_t
template <>
struct type_caster<double> : NumberWithoutBool<double, long double> {};

/// Before the call: every argument but self must hold only numbers where it holds arrays or lists.
template <>
struct process_attribute<vgc::bindings::NumericArguments> : process_attribute_default<vgc::bindings::NumericArguments> {
  static void precall(function_call& call) {
    const function_record& record = call.func;
    for (std::size_t i = record.is_method ? 1 : 0; i < call.args.size(); ++i) {
      if (handle bad = vgc::bindings::firstNonNumber(call.args[i])) {
        const std::string name =
            i < record.args.size() && record.args[i].name ? record.args[i].name : "argument " + std::to_string(i);
        throw vgc::InvalidInput(vgc::bindings::functionName(record), name,
                                "expected numbers, got " + vgc::bindings::describe(bad));
      }
    }
  }
};

}  // namespace pybind11::detail

namespace vgc::bindings {

/// What a parameter of C++ type T accepts, for error messages.
template <typename T>
std::string expected(bool plural = false) {
  using U = std::remove_cv_t<std::remove_reference_t<T>>;
  auto noun = [plural](const std::string& singular, const std::string& many) {
    return plural ? many : article(singular);
  };
  if constexpr (std::is_same_v<U, bool>) {
    return noun("bool", "bools");
  } else if constexpr (std::is_integral_v<U>) {
    const std::string range = " from " + std::to_string(std::numeric_limits<U>::min()) + " to " +
                              std::to_string(std::numeric_limits<U>::max());
    return noun("integer" + range, "integers" + range);
  } else if constexpr (std::is_floating_point_v<U>) {
    return noun("number", "numbers");
  } else if constexpr (std::is_same_v<U, std::string>) {
    return noun("string", "strings");
  } else if constexpr (std::is_base_of_v<Eigen::MatrixBase<U>, U>) {
    constexpr int rows = U::RowsAtCompileTime, cols = U::ColsAtCompileTime;
    auto size = [](int n) { return n == Eigen::Dynamic ? std::string("n") : std::to_string(n); };
    if constexpr (cols == 1) {
      if constexpr (rows == Eigen::Dynamic) return noun("1-D array of numbers", "1-D arrays of numbers");
      return noun("array of " + size(rows) + " numbers", "arrays of " + size(rows) + " numbers");
    } else if constexpr (rows == Eigen::Dynamic && cols == Eigen::Dynamic) {
      return noun("2-D array of numbers", "2-D arrays of numbers");
    } else {
      const std::string shape = size(rows) + " x " + size(cols);
      return noun(shape + " array of numbers", shape + " arrays of numbers");
    }
  } else if constexpr (py::detail::is_template_base_of<std::vector, U>::value) {
    return noun("list of " + expected<typename U::value_type>(true),
                "lists of " + expected<typename U::value_type>(true));
  } else if constexpr (py::detail::is_template_base_of<std::map, U>::value) {
    const std::string entries =
        " from " + expected<typename U::key_type>(true) + " to " + expected<typename U::mapped_type>(true);
    return noun("dict" + entries, "dicts" + entries);
  } else if constexpr (py::detail::is_template_base_of<std::shared_ptr, U>::value) {
    return expected<typename U::element_type>(plural);
  } else {
    const py::detail::type_info* info = py::detail::get_type_info(typeid(U));
    const std::string name = info ? typeName(info->type) : "object";
    return noun(name, name + " objects");
  }
}

/// True when `value` converts to a parameter of C++ type T (None only to pointers).
template <typename T>
bool converts(py::handle value) {
  using U = std::remove_cv_t<std::remove_reference_t<T>>;
  if (value.is_none() && !std::is_pointer_v<U> && !py::detail::is_template_base_of<std::shared_ptr, U>::value) {
    return false;
  }
  py::detail::make_caster<T> caster;
  try {
    return caster.load(value, true);
  } catch (const py::reference_cast_error&) {  // None inside a list of objects
    return false;
  } catch (const py::cast_error&) {
    return false;
  }
}

struct Parameter {
  std::string name;
  bool optional = false;
};

inline void collect(std::vector<Parameter>& parameters, const py::arg_v& argument) {
  parameters.push_back({argument.name, true});
}
inline void collect(std::vector<Parameter>& parameters, const py::arg& argument) {
  parameters.push_back({argument.name, false});
}
template <typename Other>
void collect(std::vector<Parameter>&, const Other&) {}

/// The parameters named by a binding's py::arg annotations, after `self` for methods.
template <typename... Extra>
std::vector<Parameter> parametersOf(bool method, const Extra&... extra) {
  std::vector<Parameter> result;
  if (method) result.push_back({"self"});
  (collect(result, extra), ...);
  return result;
}

template <typename Params>
struct Arguments;

/// Raises InvalidInput for a call no overload accepted: naming the first argument that does not
/// convert to its parameter type, a missing or unknown one, or too many.
template <typename... Params>
struct Arguments<std::tuple<Params...>> {
  static void raise(const std::string& function, std::vector<Parameter> parameters,
                    const std::vector<py::handle>& positional, const py::dict& keywords) {
    constexpr std::size_t count = sizeof...(Params);
    const std::array<bool (*)(py::handle), count> loads = {&converts<Params>...};
    const std::array<std::string (*)(bool), count> expectations = {&expected<Params>...};
    for (std::size_t i = parameters.size(); i < count; ++i) parameters.push_back({"argument " + std::to_string(i)});
    if (positional.size() > count) {
      throw InvalidInput(
          function, "arguments",
          "takes at most " + std::to_string(count) + " arguments, got " + std::to_string(positional.size()));
    }
    std::vector<py::handle> given(positional.begin(), positional.end());
    given.resize(count);
    for (const auto& [key, value] : keywords) {
      const std::string name = py::str(key);
      std::size_t index = 0;
      while (index < count && parameters[index].name != name) ++index;
      if (index == count) throw InvalidInput(function, name, "unknown argument");
      if (given[index]) throw InvalidInput(function, name, "given twice");
      given[index] = value;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (!given[i] && !parameters[i].optional) throw InvalidInput(function, parameters[i].name, "missing");
      if (given[i] && !loads[i](given[i])) {
        throw InvalidInput(function, parameters[i].name,
                           "expected " + expectations[i](false) + ", got " + describe(given[i]));
      }
    }
    throw InvalidInput(function, "arguments", "do not match the signature");
  }
};

/// The C++ parameter types of a function pointer, member function (self first) or lambda.
template <typename F>
struct Signature;
template <typename R, typename... A>
struct Signature<R (*)(A...)> {
  using Params = std::tuple<A...>;
};
template <typename R, typename C, typename... A>
struct Signature<R (C::*)(A...)> {
  using Params = std::tuple<C&, A...>;
};
template <typename R, typename C, typename... A>
struct Signature<R (C::*)(A...) const> {
  using Params = std::tuple<const C&, A...>;
};
template <typename Lambda>
struct CallOperator;
template <typename R, typename Lambda, typename... A>
struct CallOperator<R (Lambda::*)(A...) const> {
  using Params = std::tuple<A...>;
};
template <typename F, typename = void>
struct ParamsOfImpl {
  using type = typename Signature<F>::Params;
};
template <typename F>
struct ParamsOfImpl<F, std::enable_if_t<std::is_class_v<F>>> {
  using type = typename CallOperator<decltype(&F::operator())>::Params;
};
template <typename F>
using ParamsOf = typename ParamsOfImpl<F>::type;

constexpr const char* kFallbackDoc = "Any other arguments raise vgc.InvalidInputError naming the argument at fault.";

/// The fallback's positional arguments: `leading` (self, if any), then `first` unless unset, then the rest.
inline std::vector<py::handle> positionalArguments(std::vector<py::handle> leading, const AnyArgument& first,
                                                   const py::args& rest) {
  if (!first.value.is(unsetArgument())) leading.push_back(first.value);
  for (py::handle value : rest) leading.push_back(value);
  return leading;
}

/// py::module_ whose functions get the numeric check and the conversion fallback.
class Module : public py::module_ {
 public:
  explicit Module(py::module_ module) : py::module_(std::move(module)) {}

  template <typename F, typename... Extra>
  Module& def(const char* name, F&& f, const Extra&... extra) {
    using Params = ParamsOf<std::decay_t<F>>;
    py::module_::def(name, std::forward<F>(f), extra..., NumericArguments{});
    py::module_::def(
        name,
        [function = std::string(name), parameters = parametersOf(false, extra...)](AnyArgument first, py::args rest,
                                                                                   py::kwargs keywords) {
          Arguments<Params>::raise(function, parameters, positionalArguments({}, first, rest), keywords);
        },
        py::arg_v("arguments", unsetArgument(), "..."), py::doc(kFallbackDoc));
    return *this;
  }
};

/// py::class_ whose methods, constructors and property setters get the numeric check and the
/// conversion fallback.
template <typename T, typename... Options>
class Class : public py::class_<T, Options...> {
  using Base = py::class_<T, Options...>;

 public:
  using Base::Base;

  template <typename F, typename... Extra>
  Class& def(const char* name, F&& f, const Extra&... extra) {
    using Params = ParamsOf<std::decay_t<F>>;
    Base::def(name, std::forward<F>(f), extra..., NumericArguments{});
    Base::def(
        name,
        [function = className() + "." + name, parameters = parametersOf(true, extra...)](
            py::object self, AnyArgument first, py::args rest, py::kwargs keywords) {
          Arguments<Params>::raise(function, parameters, positionalArguments({self}, first, rest), keywords);
        },
        py::arg_v("arguments", unsetArgument(), "..."), py::doc(kFallbackDoc));
    return *this;
  }

  template <typename F, typename... Extra>
  Class& def_static(const char* name, F&& f, const Extra&... extra) {
    using Params = ParamsOf<std::decay_t<F>>;
    Base::def_static(name, std::forward<F>(f), extra..., NumericArguments{});
    Base::def_static(
        name,
        [function = className() + "." + name, parameters = parametersOf(false, extra...)](
            AnyArgument first, py::args rest, py::kwargs keywords) {
          Arguments<Params>::raise(function, parameters, positionalArguments({}, first, rest), keywords);
        },
        py::arg_v("arguments", unsetArgument(), "..."), py::doc(kFallbackDoc));
    return *this;
  }

  template <typename... Args, typename... Extra>
  Class& def(const py::detail::initimpl::constructor<Args...>& init, const Extra&... extra) {
    Base::def(init, extra..., NumericArguments{});
    addConstructorFallback<std::tuple<Args...>>(parametersOf(false, extra...));
    return *this;
  }

  template <typename CFunc, typename AFunc, typename R, typename... Args, typename ASignature, typename... Extra>
  Class& def(py::detail::initimpl::factory<CFunc, AFunc, R(Args...), ASignature>&& init, const Extra&... extra) {
    Base::def(std::move(init), extra..., NumericArguments{});
    addConstructorFallback<std::tuple<Args...>>(parametersOf(false, extra...));
    return *this;
  }

  template <typename C, typename D, typename... Extra>
  Class& def_readwrite(const char* name, D C::* member, const Extra&... extra) {
    Base::def_readwrite(name, member, extra...);
    // Appended to the setter's overloads: the property keeps the same setter object.
    py::cpp_function(
        [source = className(), field = std::string(name)](py::object, AnyArgument value) {
          Arguments<std::tuple<const D&>>::raise(source, {{field}}, {value.value}, py::dict());
        },
        py::is_method(*this), py::sibling(this->attr(name).attr("fset")));
    return *this;
  }

  template <typename... A>
  Class& def_readonly(A&&... arguments) {
    Base::def_readonly(std::forward<A>(arguments)...);
    return *this;
  }

  template <typename... A>
  Class& def_property_readonly(A&&... arguments) {
    Base::def_property_readonly(std::forward<A>(arguments)...);
    return *this;
  }

 private:
  std::string className() const { return py::str(this->attr("__name__")); }

  template <typename Params>
  void addConstructorFallback(std::vector<Parameter> parameters) {
    Base::def(
        "__init__",
        [function = className(), parameters](py::detail::value_and_holder&, AnyArgument first, py::args rest,
                                             py::kwargs keywords) {
          Arguments<Params>::raise(function, parameters, positionalArguments({}, first, rest), keywords);
        },
        py::detail::is_new_style_constructor(), py::arg_v("arguments", unsetArgument(), "..."), py::doc(kFallbackDoc));
  }
};

}  // namespace vgc::bindings
