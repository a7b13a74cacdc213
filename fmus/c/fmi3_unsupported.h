/*
 * The FMI 3.0 functions a co-simulation FMU without Model Exchange, Scheduled Execution,
 * clocks, derivatives or dependency queries answers alike: fmi3Error (nothing to do for
 * an empty call). Included once by an FMI 3.0 source after fmi3Functions.h; importers
 * such as fmpy bind every function of the API when they load the library.
 */
#ifndef TELEOP_FMI3_UNSUPPORTED_H
#define TELEOP_FMI3_UNSUPPORTED_H

#define UNUSED3(a, b, c) ((void)(a), (void)(b), (void)(c))

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log)
{ UNUSED3(name, token, resources); UNUSED3(visible, logging, env); (void)log; return NULL; }
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources,
                                               fmi3Boolean visible, fmi3Boolean logging, fmi3InstanceEnvironment env,
                                               fmi3LogMessageCallback log, fmi3ClockUpdateCallback clock,
                                               fmi3LockPreemptionCallback lock, fmi3UnlockPreemptionCallback unlock)
{ UNUSED3(name, token, resources); UNUSED3(visible, logging, env); UNUSED3(log, clock, lock); (void)unlock; return NULL; }
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Clock v[])
{ UNUSED3(c, vr, v); return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Clock v[])
{ UNUSED3(c, vr, v); return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n)
{ UNUSED3(c, vr, n); return fmi3Error; }
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent, size_t element[],
                                       fmi3ValueReference independent[], size_t elementOfIndependent[],
                                       fmi3DependencyKind kind[], size_t n)
{ UNUSED3(c, dependent, element); UNUSED3(independent, elementOfIndependent, kind); (void)n; return fmi3Error; }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nu,
                                        const fmi3ValueReference knowns[], size_t nk, const fmi3Float64 seed[],
                                        size_t ns, fmi3Float64 sensitivity[], size_t nsens)
{ UNUSED3(c, unknowns, nu); UNUSED3(knowns, nk, seed); UNUSED3(ns, sensitivity, nsens); return fmi3Error; }
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nu,
                                    const fmi3ValueReference knowns[], size_t nk, const fmi3Float64 seed[],
                                    size_t ns, fmi3Float64 sensitivity[], size_t nsens)
{ UNUSED3(c, unknowns, nu); UNUSED3(knowns, nk, seed); UNUSED3(ns, sensitivity, nsens); return fmi3Error; }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[],
                                  fmi3IntervalQualifier q[])
{ UNUSED3(c, vr, n); UNUSED3(v, q, 0); return fmi3Error; }
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counter[],
                                   fmi3UInt64 resolution[], fmi3IntervalQualifier q[])
{ UNUSED3(c, vr, n); UNUSED3(counter, resolution, q); return fmi3Error; }
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[])
{ UNUSED3(c, vr, n); (void)v; return fmi3Error; }
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counter[],
                                fmi3UInt64 resolution[])
{ UNUSED3(c, vr, n); UNUSED3(counter, resolution, 0); return fmi3Error; }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[])
{ UNUSED3(c, vr, n); (void)v; return fmi3Error; }
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counter[], const fmi3UInt64 resolution[])
{ UNUSED3(c, vr, n); UNUSED3(counter, resolution, 0); return fmi3Error; }
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[])
{ UNUSED3(c, vr, n); (void)v; return fmi3Error; }
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counter[], const fmi3UInt64 resolution[])
{ UNUSED3(c, vr, n); UNUSED3(counter, resolution, 0); return fmi3Error; }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { (void)c; return fmi3Error; }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { (void)c; return fmi3Error; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter, fmi3Boolean *term)
{ UNUSED3(c, noSet, enter); (void)term; return fmi3Error; }
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { (void)c; (void)t; return fmi3Error; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n)
{ UNUSED3(c, x, n); return fmi3Error; }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n)
{ UNUSED3(c, dx, n); return fmi3Error; }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) { UNUSED3(c, z, n); return fmi3Error; }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) { UNUSED3(c, x, n); return fmi3Error; }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n)
{ UNUSED3(c, x, n); return fmi3Error; }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { (void)c; *n = 0; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { (void)c; *n = 0; return fmi3OK; }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 order[],
                                    fmi3Float64 v[], size_t nv)
{ UNUSED3(c, vr, n); UNUSED3(order, v, nv); return fmi3Error; }
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t)
{ UNUSED3(c, clock, t); return fmi3Error; }

#endif
