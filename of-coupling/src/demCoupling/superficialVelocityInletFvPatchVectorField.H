/*---------------------------------------------------------------------------*\
    foamdem: superficialVelocityInlet, an inlet that fixes the superficial velocity.

    demPimpleFoam solves for the interstitial velocity U; the volume flux of fluid through a
    face is alpha_f U.Sf. A bed resting on the inlet (alpha about 0.5 in its first cells) would
    take only alpha times a prescribed U. This condition sets, face by face,

        U_b = U_s(t) / alpha_b,

    so that alpha_b U_b = U_s(t): the superficial velocity is prescribed whatever the bed does,
    uniformly over the patch. Physically it is an ideal gas distributor (one whose own pressure
    drop is much larger than the bed's, so the flow enters evenly); it also removes the plenum
    below a bed and the bed-end face between particle-free and bed cells. alpha_b is the
    patch value of the field named by `alpha` (default "alpha"); without that field (plain
    pimpleFoam) alpha_b = 1 and the condition is a uniform fixed value.
    OpenFOAM's interstitialInletVelocity does the same for a value fixed in time; this one
    takes any Function1 of time, for ramps through minimum fluidisation.

        inlet
        {
            type                 superficialVelocityInlet;
            superficialVelocity  table ((0 (0 0 0)) (1.2 (0 0 0.03)));   // any Function1
            alpha                alpha;      // optional
            value                uniform (0 0 0);
        }
\*---------------------------------------------------------------------------*/
#ifndef superficialVelocityInletFvPatchVectorField_H
#define superficialVelocityInletFvPatchVectorField_H

#include "fixedValueFvPatchFields.H"
#include "Function1.H"

namespace Foam
{

class superficialVelocityInletFvPatchVectorField
:
    public fixedValueFvPatchVectorField
{
    //- Superficial velocity against time
    autoPtr<Function1<vector>> superficial_;

    //- Name of the fluid volume fraction field
    word alphaName_;

public:

    TypeName("superficialVelocityInlet");

    superficialVelocityInletFvPatchVectorField
    (
        const fvPatch&,
        const DimensionedField<vector, volMesh>&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const fvPatch&,
        const DimensionedField<vector, volMesh>&,
        const dictionary&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&,
        const fvPatch&,
        const DimensionedField<vector, volMesh>&,
        const fvPatchFieldMapper&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&,
        const DimensionedField<vector, volMesh>&
    );

    virtual tmp<fvPatchVectorField> clone() const
    {
        return tmp<fvPatchVectorField>
        (
            new superficialVelocityInletFvPatchVectorField(*this)
        );
    }

    virtual tmp<fvPatchVectorField> clone
    (
        const DimensionedField<vector, volMesh>& iF
    ) const
    {
        return tmp<fvPatchVectorField>
        (
            new superficialVelocityInletFvPatchVectorField(*this, iF)
        );
    }

    //- Sets U_b = U_s(t)/alpha_b
    virtual void updateCoeffs();

    virtual void write(Ostream&) const;
};

} // End namespace Foam

#endif
