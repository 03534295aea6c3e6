// granum's contact-level cross-check, MercuryDPM side.
//
//   granum_contact SCENARIOS.txt OUT_DIR
//
// Reads the scenarios of tools/mercurydpm/contact_scenarios.txt (format in
// that file), runs each in MercuryDPM with LinearViscoelasticFrictionSpecies
// and the study's material, and writes per scenario
//   OUT_DIR/NAME.particles.csv  step,time,id,x,y,z,vx,vy,vz,wx,wy,wz
//   OUT_DIR/NAME.contacts.csv   step,p,i,delta,fx,fy,fz,cx,cy,cz
// after every step (state at the end of the step; a contact's force and
// couple are those on body p, the lower particle id; i = -1 is the floor).
// granum's test crates/granum-dem/tests/mercurydpm_contact.rs runs the same
// scenarios and compares the two series.

#include "Mercury3D.h"
#include "Species/LinearViscoelasticFrictionSpecies.h"
#include "Walls/InfiniteWall.h"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Body {
    bool fixed = false;
    double r = 0.5;
    Vec3D x, v, w;
};

struct Scenario {
    std::string name;
    double muS = 0, muR = 0, muT = 0, gz = 0, dt = 0;
    unsigned steps = 0;
    bool floor = false;
    double floorZ = 0;
    std::vector<Body> bodies;
};

[[noreturn]] void fail(const std::string& file, int line, const std::string& what)
{
    std::fprintf(stderr, "%s:%d: %s\n", file.c_str(), line, what.c_str());
    std::exit(2);
}

std::vector<Scenario> readScenarios(const std::string& path)
{
    std::ifstream in(path);
    if (!in) fail(path, 0, "cannot open the scenario file");
    std::vector<Scenario> all;
    Scenario* cur = nullptr;
    std::string text;
    int line = 0;
    while (std::getline(in, text)) {
        ++line;
        auto hash = text.find('#');
        if (hash != std::string::npos) text.resize(hash);
        std::istringstream s(text);
        std::string key;
        if (!(s >> key)) continue;
        if (key == "scenario") {
            all.emplace_back();
            cur = &all.back();
            if (!(s >> cur->name >> cur->muS >> cur->muR >> cur->muT >> cur->gz >> cur->dt >> cur->steps))
                fail(path, line, "expected: scenario NAME MU_S MU_R MU_T GRAVITY_Z DT STEPS");
        } else if (key == "particle") {
            if (!cur) fail(path, line, "particle outside a scenario");
            Body b;
            std::string kind;
            if (!(s >> kind >> b.r >> b.x.X >> b.x.Y >> b.x.Z >> b.v.X >> b.v.Y >> b.v.Z >> b.w.X >> b.w.Y >> b.w.Z))
                fail(path, line, "expected: particle free|fixed R X Y Z VX VY VZ WX WY WZ");
            if (kind != "free" && kind != "fixed") fail(path, line, "kind must be free or fixed, not " + kind);
            b.fixed = kind == "fixed";
            if (b.fixed && (b.w.X != 0 || b.w.Y != 0 || b.w.Z != 0))
                fail(path, line, "a fixed particle does not rotate: W must be 0 0 0");
            cur->bodies.push_back(b);
        } else if (key == "floor") {
            if (!cur) fail(path, line, "floor outside a scenario");
            if (!(s >> cur->floorZ)) fail(path, line, "expected: floor Z");
            cur->floor = true;
        } else if (key == "end") {
            cur = nullptr;
        } else {
            fail(path, line, "unknown keyword " + key + " (scenario, particle, floor, end)");
        }
    }
    if (all.empty()) fail(path, line, "no scenario in the file");
    return all;
}

class ContactRun : public Mercury3D {
public:
    ContactRun(const Scenario& sc, const std::string& outDir) : sc_(sc)
    {
        setName("granum_contact_" + sc.name);
        setDomain(Vec3D(-5, -5, -5), Vec3D(5, 5, 5));
        setGravity(Vec3D(0, 0, sc.gz));
        setTimeStep(sc.dt);
        setTimeMax(1e20);
        setSaveCount(1u << 30);
        dataFile.setFileType(FileType::NO_FILE);
        fStatFile.setFileType(FileType::NO_FILE);
        eneFile.setFileType(FileType::NO_FILE);
        restartFile.setFileType(FileType::NO_FILE);
        statFile.setFileType(FileType::NO_FILE);
        setParticlesWriteVTK(false);

        species_ = speciesHandler.copyAndAddObject(LinearViscoelasticFrictionSpecies());
        const double k = 2000.0, g = 2.5;
        species_->setDensity(6.0 / constants::pi);
        species_->setStiffness(k);
        species_->setDissipation(g);
        species_->setSlidingStiffness(2.0 / 7.0 * k);
        species_->setSlidingDissipation(g);
        species_->setSlidingFrictionCoefficient(sc.muS);
        species_->setRollingStiffness(0.4 * k);
        species_->setRollingDissipation(g);
        species_->setRollingFrictionCoefficient(sc.muR);
        species_->setTorsionStiffness(0.4 * k);
        species_->setTorsionDissipation(g);
        species_->setTorsionFrictionCoefficient(sc.muT);

        particles_.open(outDir + "/" + sc.name + ".particles.csv");
        contacts_.open(outDir + "/" + sc.name + ".contacts.csv");
        if (!particles_ || !contacts_) fail(outDir, 0, "cannot write the output files");
        particles_ << "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz\n" << std::setprecision(17);
        contacts_ << "step,p,i,delta,fx,fy,fz,cx,cy,cz\n" << std::setprecision(17);
    }

    void setupInitialConditions() override
    {
        if (sc_.floor) {
            InfiniteWall w;
            w.setSpecies(species_);
            w.set(Vec3D(0, 0, -1), Vec3D(0, 0, sc_.floorZ));
            wallHandler.copyAndAddObject(w);
        }
        for (const Body& b : sc_.bodies) {
            SphericalParticle p;
            p.setSpecies(species_);
            p.setRadius(b.r);
            p.setPosition(b.x);
            p.setVelocity(b.v);
            p.setAngularVelocity(b.w);
            if (b.fixed) {
                p.fixParticle();
                p.setVelocity(b.v);
            }
            particleHandler.copyAndAddObject(p);
        }
        setRotation(true);
    }

    // Called at the start of every step, before anything moves: the state
    // is the one at the end of the previous step, and the interactions left
    // are those of that step's force computation.
    void writeOutputFiles() override
    {
        const unsigned step = getNumberOfTimeSteps();
        if (step == 0 || step > sc_.steps) return;
        for (BaseParticle* p : particleHandler) {
            const Vec3D &x = p->getPosition(), &v = p->getVelocity(), &w = p->getAngularVelocity();
            particles_ << step << ',' << getTime() << ',' << p->getId() << ',' << x.X << ',' << x.Y << ','
                       << x.Z << ',' << v.X << ',' << v.Y << ',' << v.Z << ',' << w.X << ',' << w.Y << ','
                       << w.Z << '\n';
        }
        for (BaseInteraction* c : interactionHandler) {
            if (c->getTimeStamp() != step) continue;  // not touched in that step
            auto* a = dynamic_cast<BaseParticle*>(c->getP());
            auto* b = dynamic_cast<BaseParticle*>(c->getI());
            Vec3D f = c->getForce(), t = c->getTorque();
            long p, i;
            if (a == nullptr || b == nullptr) {  // particle and wall: the force on the particle
                p = static_cast<long>((a ? a : b)->getId());
                i = -1;
            } else {  // the force and couple stored act on the lower id
                p = static_cast<long>(std::min(a->getId(), b->getId()));
                i = static_cast<long>(std::max(a->getId(), b->getId()));
            }
            contacts_ << step << ',' << p << ',' << i << ',' << c->getOverlap() << ',' << f.X << ',' << f.Y << ','
                      << f.Z << ',' << t.X << ',' << t.Y << ',' << t.Z << '\n';
        }
    }

    bool continueSolve() const override { return getNumberOfTimeSteps() <= sc_.steps; }

private:
    Scenario sc_;
    LinearViscoelasticFrictionSpecies* species_ = nullptr;
    std::ofstream particles_, contacts_;
};

}  // namespace

int main(int argc, char* argv[])
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: granum_contact SCENARIOS.txt OUT_DIR\n");
        return 2;
    }
    for (const Scenario& sc : readScenarios(argv[1])) {
        ContactRun run(sc, argv[2]);
        run.solve();
        std::printf("%s: %u steps\n", sc.name.c_str(), sc.steps);
    }
    return 0;
}
