"""H-infinity synthesis: weights, generalized plants, LMI solvers, certificates, export."""

from synthesis.checks import (CertificationError, InfeasibleError, NumericalError, PlantError,
                              SolverTimeLimitError, SynthesisError, SynthesisWarning,
                              UnstableControllerError)
from synthesis.certificate import Certificate, certify
from synthesis.hinfsyn import HinfResult, hinfsyn
from synthesis.lmi import PoleRegion, solve_lmi

from synthesis.weights import (absorbed_power_weight, constant, integrator, makeweight, transfer_function,
                               wk_weight)
from synthesis.design import (Design, DesignFileError, DesignSpec, GeneralizedPlant, build_generalized_plant,
                              design_from_dict, load_design, shipped_design, shipped_designs, synthesize)
from synthesis.export import ControllerRecord, load_controller, save_controller
from synthesis.symmetry import MirrorDesign, MirrorSplit, SymmetryError, hinfsyn_mirror, split_mirror
from synthesis.transform import (DiscretizationResult, RecertificationResult, ReductionResult, SampleRateWarning,
                                 discretize, recertify, reduce)
from synthesis.mixed import Channel, ChannelResult, H2Result, MixedResult, h2hinfsyn, h2syn
from synthesis.analysis import AnalysisMember, RobustnessAnalysis, analyze, analyze_design, analyze_points
from synthesis.discrete import DiscreteCertificate, DiscreteHinfResult, certify_discrete, dhinfsyn
