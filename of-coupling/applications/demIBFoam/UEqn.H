// Momentum per unit mass over the whole domain (particles filled with fluid), pimpleFoam's
tmp<fvVectorMatrix> tUEqn
(
    fvm::ddt(U) + fvm::div(phi, U)
  + turbulence->divDevReff(U)
 ==
    fvOptions(U)
);
fvVectorMatrix& UEqn = tUEqn.ref();
// the mean pressure gradient of a periodic box, as a uniform source
UEqn += meanPressureGradient;
// the particles' forcing (forcing.H): subCell's hIB is per unit cell volume, blend's per unit
// solid volume on the share lambda of each cell
if (subCellForcing)
{
    UEqn -= hIB;
}
else
{
    UEqn -= lambda*hIB;
}

UEqn.relax();

fvOptions.constrain(UEqn);

if (pimple.momentumPredictor())
{
    solve(UEqn == -fvc::grad(p));

    fvOptions.correct(U);
}
