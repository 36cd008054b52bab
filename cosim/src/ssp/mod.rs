//! SSP 1.0 (System Structure and Parameterization): [`export_ssp`] writes a scenario as an
//! `.ssp` archive, [`import_ssp`] reads one (ours or another tool's) back into a
//! [`Scenario`](crate::Scenario) that runs through the normal runner.
//!
//! # Archive
//! ```text
//! SystemStructure.ssd        the system (below)
//! resources/<fmu>.fmu        one per [fmus] entry the instances use: the builtin FMUs as
//!                            the scenario's resolver packs them, or the scenario's own files
//! ```
//!
//! # SystemStructure.ssd
//! ```xml
//! <ssd:SystemStructureDescription version="1.0" name="paper" generationTool="orchestrator …"
//!     xmlns:ssd=… xmlns:ssc=… xmlns:ssv=… xmlns:ssb=… xmlns:ssm=…>   (SSP1 namespaces)
//!   <ssd:System name="paper" description="…">
//!     <ssd:Elements>
//!       <ssd:Component name="uav1" type="application/x-fmu-sharedlibrary"
//!                      source="resources/uav.fmu" implementation="CoSimulation">
//!         <ssd:Connectors>        every input, output, parameter and calculatedParameter of
//!                                 the FMU, in ModelVariables order, but String parameters
//!                                 (OMSimulator cannot read them; their values stay in the
//!                                 bindings)
//!           <ssd:Connector name="xi_p_x" kind="input"><ssc:Real/></ssd:Connector> …
//!         </ssd:Connectors>
//!         <ssd:ParameterBindings> only for instances with start values
//!           <ssd:ParameterBinding>
//!             <ssd:ParameterValues>
//!               <ssv:ParameterSet version="1.0" name="uav1">
//!                 <ssv:Parameters>
//!                   <ssv:Parameter name="x0"><ssv:Real value="1.0"/></ssv:Parameter> …
//!       </ssd:Component> …
//!     </ssd:Elements>
//!     <ssd:Connections>          every connection, output → input, in scenario order
//!       <ssd:Connection startElement="network" startConnector="a1_xi_p_x"
//!                       endElement="uav1" endConnector="xi_p_x"/> …
//!     <ssd:Annotations>          OMSimulator's master algorithm, which it needs to add the
//!                                system (other tools ignore it)
//!       <ssc:Annotation type="org.openmodelica">
//!         <oms:Annotations xmlns:oms=…><oms:SimulationInformation>
//!           <oms:FixedStepMaster description="oms-ma" stepSize="0.001"/>
//!   </ssd:System>
//!   <ssd:DefaultExperiment startTime="0.001" stopTime="40.0">
//!     <ssd:Annotations>
//!       <ssc:Annotation type="org.formation-fmu.cosim">
//!         <fc:CoSimulation xmlns:fc="urn:org.formation-fmu:ssp:cosim:1" version="1"
//!             stepSize="0.001" algorithm="gauss-seidel" recordInterval="0.01">
//!           <fc:Order><fc:Instance name="…"/>…</fc:Order>          (if [experiment] order)
//!           <fc:Record><fc:Variable name="uav1.pos_x"/>…</fc:Record> (if [record] variables)
//!           <fc:Extension table="network" format="toml">…TOML…</fc:Extension>
//!                      one per extension table, as the resolver fills it in for a run
//!                      (here the formation study's [network])
//! ```
//! Numbers are written as the shortest decimal that reads back to the same `f64`, so an
//! export → import round trip gives the same scenario and a byte-identical `results.csv`.
//! Units are not exported (connectors carry no `unit`, and the SSD has no `ssd:Units`).
//!
//! # Import
//! Reads `SystemStructure.ssd`: the components (FMUs, co-simulation), their connectors,
//! the connections (oriented output → input), the parameter bindings of the components and
//! of the system (inline `ssd:ParameterValues` or `.ssv` files named by `source`, relative
//! to the SSD or, with `sourceBase="component"`, to the FMU; `prefix` honoured; later
//! bindings and system bindings take precedence), the default experiment and our
//! annotation, whose extension tables (and the `fc:Network` of earlier exports, as the
//! `network` table) become the scenario's extensions for [`ImportOptions::resolver`]. The
//! communication step is [`ImportOptions::step`] (the `--step` option) if given, else our
//! annotation's, else a `FixedStepMaster stepSize` in another tool's annotation
//! (OMSimulator writes one); without any of them the import fails and says so. The FMUs
//! are extracted into [`ImportOptions::extract_dir`].
//!
//! Features the orchestrator cannot honour are errors that name them: nested systems,
//! SSD/SSP components, Model Exchange components, signal dictionaries, parameter mappings,
//! connection transformations, unit conversions, connections to the system's own connectors
//! or to parameters, `inout` connectors, Enumeration and Binary parameter values, parameter
//! sources by URL. Geometry and graphical elements are ignored (they do not change the
//! simulation); annotations of other tools are ignored with a log message.

mod export;
mod import;

pub use export::{export_ssp, ExportSummary};
pub use import::{import_for_run, import_ssp, is_ssp, ImportOptions};

/// `ssd:` namespace (SSP 1.0).
pub(crate) const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// `ssc:` namespace (SSP 1.0).
pub(crate) const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// `ssv:` namespace (SSP 1.0).
pub(crate) const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// `ssb:` namespace (SSP 1.0).
pub(crate) const NS_SSB: &str = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary";
/// `ssm:` namespace (SSP 1.0).
pub(crate) const NS_SSM: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";
/// Namespace of the element inside our annotation.
pub(crate) const NS_COSIM: &str = "urn:org.formation-fmu:ssp:cosim:1";
/// `type` of our `ssc:Annotation`.
pub(crate) const ANNOTATION_TYPE: &str = "org.formation-fmu.cosim";
/// `type` of OMSimulator's `ssc:Annotation`.
pub(crate) const OMS_ANNOTATION_TYPE: &str = "org.openmodelica";
/// The `oms:` namespace, as OMSimulator writes it.
pub(crate) const NS_OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// The default SSD of an SSP.
pub(crate) const SSD_ENTRY: &str = "SystemStructure.ssd";
/// MIME type of FMU components.
pub(crate) const FMU_MIME: &str = "application/x-fmu-sharedlibrary";
/// MIME type of SSV parameter sets.
pub(crate) const SSV_MIME: &str = "application/x-ssp-parameter-set";

/// An `f64` as xs:double: the shortest decimal that reads back to the same value, `INF`,
/// `-INF` or `NaN`.
pub fn xs_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}
