"""``susp plot``: the paper's figures from a results or a jamming dataset.

    susp plot results.nc --kind flow-curve --delta 4 --phi 0.57 --per alpha --plot fig1c.png
    susp plot results.nc --kind flow-curve --delta 4 --alpha 0.25 --per phi --plot fig1b.png
    susp plot results.nc --kind flow-curve --alpha 0.5 --phi 0.57 --per delta --plot fig2c.png
    susp plot results.nc --kind eta-alpha  --delta 4 --stress 100 --per phi --plot fig1d.png
    susp plot results.nc --kind eta-alpha  --delta 4 --phi 0.57 --per stress --plot fig1e.png
    susp plot jamming.nc --kind jamming [--results results.nc] --plot fig2ab.png
    susp plot results.nc --kind contacts   --delta 4 --phi 0.57 --stress 100 --plot fig4a.png
    susp plot results.nc --kind eta-phi    --delta 4 --stress 100 --plot eta_phi.png   # one line per alpha
    susp plot psd.nc     --kind flow-curve --phi 0.55 --per psd --plot flow.png       # a campaign over PSDs
    susp plot psd.nc     --kind flow-curve --psd ln03 --per phi --plot flow.png
    susp plot psd.nc     --kind eta-phi    --stress inf --plot eta_phi.png             # one line per psd

A selection option may be left out when the dataset has a single value of it.
Everything is checked before the figure is drawn; the figure is written
atomically.
"""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from susp_cli.commands.options import FLOAT, PATH, TEXT, Eta0Opt, Sigma0Opt, alias, choices
from susp_cli.errors import InputError, either
from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU, YS_CONSTANTS, YS_DEFAULT
from susp_cli.units import ETA0_OPTION, SIGMA0_OPTION, PhysicalUnits

KINDS = {
    "flow-curve": "eta_r against stress per alpha or per phi (Fig. 1b-c), per delta (Fig. 2c), or per psd",
    "eta-alpha": "eta_r against alpha per phi or per stress (Fig. 1d-e)",
    "jamming": "phi_J^0 and phi_J^mu against alpha per delta with Yu-Standish (Fig. 2a-b)",
    "contacts": "contact contributions eta_r^LL, LS, SS over eta_r against alpha (Fig. 4a)",
    "eta-phi": "eta_r against phi per alpha, or per psd",
}
# which selection options each kind (and --per) uses
PER_CHOICES = {"flow-curve": ("alpha", "phi", "delta"), "eta-alpha": ("phi", "stress")}
PSD_PER_CHOICES = {"flow-curve": ("psd", "phi")}  # a campaign over PSDs
PER_DEFAULT = {"flow-curve": "alpha", "eta-alpha": "phi"}
# the kinds a campaign over PSDs can draw (the others are figures over alpha, or of the L/S pairs)
PSD_KINDS = ("flow-curve", "eta-phi")
RESULTS_SCHEMA, JAMMING_SCHEMA = "susp-results-1", "susp-jamming-1"


def dataset_kind(ds) -> str:
    """``"results"`` or ``"jamming"``: from the ``schema`` attribute, else from the dimensions."""
    from susp_cli.schema import composition_dims, results_dims

    schema = str(ds.attrs.get("schema", ""))
    if schema == RESULTS_SCHEMA:
        return "results"
    if schema == JAMMING_SCHEMA:
        return "jamming"
    if all(d in ds.dims for d in results_dims(ds)):
        return "results"
    if set(ds.dims) == set(composition_dims(ds)) and ("phi_j0" in ds or "phi_jmu" in ds):
        return "jamming"
    return "unknown"


def _used_options(kind: str, per: str | None, psd: bool = False) -> set[str]:
    """The options --kind (and --per) use; ``psd``: for a campaign over PSDs."""
    # the figures with a stress or a viscosity to show in Pa and Pa s
    units = {SIGMA0_OPTION, ETA0_OPTION}
    if kind == "flow-curve" and psd:
        return {"--per", "--phi" if per == "psd" else "--psd"} | units
    if kind == "flow-curve" and per == "delta":
        return {"--per", "--alpha", "--phi"} | units
    if kind == "flow-curve":
        return {"--delta", "--per", "--phi" if per == "alpha" else "--alpha"} | units
    if kind == "eta-phi":
        return ({"--stress"} if psd else {"--delta", "--stress"}) | units
    if kind == "eta-alpha":
        return {"--delta", "--per", "--stress" if per == "phi" else "--phi"} | units
    if kind == "contacts":
        return {"--delta", "--phi", "--stress"}
    return {"--delta", "--results", "--ys-constants"}


def make_figure(file: str, kind: str, *, delta=None, phi=None, alpha=None, stress=None, per=None,
                results: str | None = None, ys_constants: str | None = None,
                sigma0_pa: float | None = None, eta0_pa_s: float | None = None, psd: str | None = None):
    """Validate the request, open the data and draw the figure (not saved).

    ``sigma0_pa`` [Pa] and ``eta0_pa_s`` [Pa s] draw stresses and viscosities in SI units too;
    ``psd``: the PSD name held fixed (flow-curve --per phi of a campaign over PSDs)."""
    from susp_cli.model.io import open_dataset

    if kind not in KINDS:
        raise InputError(f"--kind = {kind}: must be one of {', '.join(KINDS)}")
    units = PhysicalUnits.from_options(sigma0_pa, eta0_pa_s)
    if ys_constants is not None:
        if ys_constants not in YS_CONSTANTS:
            raise InputError(f"--ys-constants = {ys_constants}: must be one of {', '.join(YS_CONSTANTS)}")

    # the file says which options apply: a campaign over PSDs has psd in place of (delta, alpha)
    what = "a results.nc from `susp run` or a jamming.nc from `susp fit`"
    ds = open_dataset(file, "FILE", what)
    is_psd = "psd" in ds.dims
    if is_psd and kind not in PSD_KINDS:
        raise InputError(f"--kind {kind}: not for {file}, a campaign over PSDs (dimension psd, no delta or alpha); "
                         f"it draws --kind {' or '.join(PSD_KINDS)}")
    per_choices = PSD_PER_CHOICES if is_psd else PER_CHOICES
    if per is not None and kind in per_choices and per not in per_choices[kind]:
        raise InputError(f"--per = {per}: must be {either(per_choices[kind])} for --kind {kind}"
                         + (f" of {file}, a campaign over PSDs" if is_psd else ""))
    if kind in per_choices and per is None:
        per = per_choices[kind][0] if is_psd else PER_DEFAULT[kind]
    given = {"--delta": delta, "--phi": phi, "--alpha": alpha, "--stress": stress, "--per": per, "--psd": psd,
             "--results": results, "--ys-constants": ys_constants, SIGMA0_OPTION: sigma0_pa,
             ETA0_OPTION: eta0_pa_s}
    used = _used_options(kind, per, is_psd)
    for name, value in given.items():
        if value is not None and name not in used:
            how = f" --per {per}" if kind in PER_CHOICES else ""
            raise InputError(f"{name}: not used by --kind {kind}{how} (it uses {', '.join(sorted(used))})")
    have = dataset_kind(ds)
    need = "jamming" if kind == "jamming" else "results"
    if have != need:
        found = {"results": "a results dataset", "jamming": "a jamming dataset"}.get(
            have, "neither a results nor a jamming dataset")
        wanted = ("a jamming dataset (jamming.nc from `susp fit`)" if need == "jamming"
                  else "a results dataset (results.nc from `susp run`)")
        raise InputError(f"FILE = {file}: is {found}; --kind {kind} needs {wanted}")

    from susp_cli.plotting import results as rp

    if kind == "flow-curve":
        return rp.flow_curves(ds, delta=delta, phi=phi, alpha=alpha, per=per, psd=psd, units=units)
    if kind == "eta-phi":
        return rp.eta_phi(ds, delta=delta, stress=stress, units=units)
    if kind == "eta-alpha":
        return rp.eta_alpha(ds, delta=delta, phi=phi, stress=stress, per=per, units=units)
    if kind == "contacts":
        return rp.contact_contributions(ds, delta=delta, phi=phi, stress=stress)
    res = None
    if results is not None:
        res = open_dataset(results, "--results", "a results.nc from `susp run`")
        if dataset_kind(res) != "results":
            raise InputError(f"--results = {results}: is not a results dataset (needs a results.nc from `susp run`)")
    # as `susp fit --plot`: the monodisperse defaults where no pure species was fitted
    ys = rp.yu_standish_from_endpoints(ds, ys_constants or YS_DEFAULT, fallback=(DEFAULT_PHI_J0, DEFAULT_PHI_JMU))
    return rp.jamming_points(ds, ys=ys, results=res, delta=delta,
                             ys_label=f"Yu-Standish ({ys_constants or YS_DEFAULT})")


def register(app: typer.Typer) -> None:
    @app.command("plot")
    def plot(
        file: Annotated[str, typer.Argument(help="results.nc (from `susp run`) or jamming.nc (from `susp fit`)",
                                            show_default=False, metavar="FILE")],
        kind: Annotated[str, typer.Option("--kind", metavar=choices(KINDS),
                                          help="figure: " + "; ".join(f"{k}: {v}" for k, v in KINDS.items()),
                                          show_default=False)],
        plot: Annotated[Optional[str], typer.Option("--plot", metavar=PATH, show_default=False,
                                                    help="image to write (.png, .pdf or .svg; required)")] = None,
        output: Annotated[Optional[str], typer.Option("--output", "-o", hidden=True)] = None,  # old --plot
        delta: Annotated[Optional[float], typer.Option("--delta", metavar=FLOAT,
                                                       help="size ratio a_L/a_S to show (needed when the file has "
                                                            "several; jamming: all when left out)")] = None,
        phi: Annotated[Optional[float], typer.Option("--phi", metavar=FLOAT,
                                                     help="solids volume fraction held fixed")] = None,
        alpha: Annotated[Optional[float], typer.Option("--alpha", metavar=FLOAT,
                                                       help="small-particle fraction of the solids held fixed "
                                                            "(flow-curve --per phi or --per delta)")] = None,
        stress: Annotated[Optional[float], typer.Option("--stress", metavar=FLOAT,
                                                        help="stress sigma/sigma0 held fixed, "
                                                             "sigma0 = F0/(6 pi a_S^2)")] = None,
        per: Annotated[Optional[str], typer.Option("--per", metavar=choices(("alpha", "phi", "delta", "stress", "psd")),
                                                   help="one line per: alpha, phi or delta (flow-curve, default alpha; "
                                                        "psd or phi for a campaign over PSDs, default psd); "
                                                        "phi or stress (eta-alpha, default phi)")] = None,
        psd: Annotated[Optional[str], typer.Option("--psd", metavar=TEXT,
                                                   help="name of the PSD held fixed (flow-curve --per phi of a "
                                                        "campaign over PSDs)")] = None,
        results: Annotated[Optional[str], typer.Option("--results", metavar=PATH,
                                                       help="jamming: also show the sampled (alpha, phi) state "
                                                            "points of this results.nc")] = None,
        ys_constants: Annotated[Optional[str], typer.Option("--ys-constants", metavar=choices(YS_CONSTANTS),
                                                            show_default=YS_DEFAULT,
                                                            help="jamming: Yu-Standish constant set")] = None,
        sigma0_pa: Sigma0Opt = None,
        eta0_pa_s: Eta0Opt = None,
    ) -> None:
        """Draw one of the paper's figures from a results or jamming dataset."""
        from susp_cli.model.io import FIGURE_SUFFIXES, check_output_path
        from susp_cli.plotting.common import save

        target, option = alias(plot, "--plot", output, "--output")
        if target is None:
            raise InputError("--plot: required (the image to write, .png, .pdf or .svg)")
        check_output_path(target, option, FIGURE_SUFFIXES)
        fig = make_figure(file, kind, delta=delta, phi=phi, alpha=alpha, stress=stress, per=per,
                          results=results, ys_constants=ys_constants, sigma0_pa=sigma0_pa, eta0_pa_s=eta0_pa_s,
                          psd=psd)
        save(fig, target)
        typer.echo(f"wrote {target} ({kind})")
