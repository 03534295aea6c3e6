// granum's cell-level cross-check, MercuryDPM side: the Cartesian
// split-bottom shear cell of docs/physics.md section 3 in three stages (rough
// walls, fill, shear), every stage with LinearViscoelasticFrictionSpecies and
// the point's friction coefficients (as granum runs it), chained through
// MercuryDPM restart files in OUT_DIR.
//
//   granum_cell --out DIR [--mu-s 0.5] [--mu-r 0] [--mu-t 0] [--width 20]
//               [--length 5] [--height 15] [--seed 1] [--velocity 0.0125]
//               [--t-max 1500] [--save-every 10] [--stage all|walls|fill|shear]
//
// In DIR: walls.restart, fill.restart, and from the shear stage shear.data,
// shear.fstat, shear.ene, shear.restart (frames every --save-every time
// units from t = 0), plus cell.txt with the settings and what each stage
// ended with. Flow particles that enter the rough walls are kept, as in
// MercuryDPM's own shear-cell drivers; cell.txt counts them at the end.

#include "Mercury3D.h"
#include "Boundaries/PeriodicBoundary.h"
#include "Species/LinearViscoelasticFrictionSpecies.h"
#include "Walls/InfiniteWall.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <unistd.h>

namespace {

struct Settings {
    double muS = 0.5, muR = 0, muT = 0;
    double width = 20, length = 5, height = 15, wall = 1;
    unsigned long seed = 1;
    double velocity = 0.0125;  // each side: x > 0 moves +v, x <= 0 moves -v
    double tMax = 1500, saveEvery = 10;
    double minSettle = 20, maxSettle = 1000;  // pour stages (granum's defaults)
    std::string out, stage = "all";
};

[[noreturn]] void usage(const std::string& why)
{
    std::fprintf(stderr,
                 "granum_cell: %s\nusage: granum_cell --out DIR [--mu-s X] [--mu-r X] [--mu-t X] [--width W] "
                 "[--length L] [--height H] [--seed N] [--velocity V] [--t-max T] [--save-every T] "
                 "[--stage all|walls|fill|shear]\n",
                 why.c_str());
    std::exit(2);
}

Settings parse(int argc, char* argv[])
{
    Settings s;
    std::map<std::string, double*> num = {{"--mu-s", &s.muS},         {"--mu-r", &s.muR},
                                          {"--mu-t", &s.muT},         {"--width", &s.width},
                                          {"--length", &s.length},    {"--height", &s.height},
                                          {"--velocity", &s.velocity}, {"--t-max", &s.tMax},
                                          {"--save-every", &s.saveEvery}};
    for (int k = 1; k < argc; k += 2) {
        std::string key = argv[k];
        if (k + 1 >= argc) usage(key + " needs a value");
        std::string val = argv[k + 1];
        char* end = nullptr;
        if (key == "--out") {
            s.out = val;
        } else if (key == "--stage") {
            if (val != "all" && val != "walls" && val != "fill" && val != "shear")
                usage("--stage is all, walls, fill or shear, not " + val);
            s.stage = val;
        } else if (key == "--seed") {
            s.seed = std::strtoul(val.c_str(), &end, 10);
            if (*end) usage("--seed takes an integer, not " + val);
        } else if (num.count(key)) {
            *num[key] = std::strtod(val.c_str(), &end);
            if (*end || !std::isfinite(*num[key])) usage(key + " takes a number, not " + val);
        } else {
            usage("unknown option " + key);
        }
    }
    if (s.out.empty()) usage("--out DIR is required");
    return s;
}

void setMaterial(LinearViscoelasticFrictionSpecies& sp, const Settings& s)
{
    const double k = 2000.0, g = 2.5;
    sp.setDensity(6.0 / constants::pi);
    sp.setStiffness(k);
    sp.setDissipation(g);
    sp.setSlidingStiffness(2.0 / 7.0 * k);
    sp.setSlidingDissipation(g);
    sp.setSlidingFrictionCoefficient(s.muS);
    sp.setRollingStiffness(0.4 * k);
    sp.setRollingDissipation(g);
    sp.setRollingFrictionCoefficient(s.muR);
    sp.setTorsionStiffness(0.4 * k);
    sp.setTorsionDissipation(g);
    sp.setTorsionFrictionCoefficient(s.muT);
}

void quietFiles(DPMBase& d)
{
    d.dataFile.setFileType(FileType::NO_FILE);
    d.fStatFile.setFileType(FileType::NO_FILE);
    d.eneFile.setFileType(FileType::NO_FILE);
    d.statFile.setFileType(FileType::NO_FILE);
    d.restartFile.setFileType(FileType::ONE_FILE);
    d.setParticlesWriteVTK(false);
    d.setWallsWriteVTK(false);
}

// Random sequential insertion of n spheres (radii uniform in [rMin, s rMin],
// the first at s rMin) into x in [xMin + r, xMax - r], y in [r, L - r], z
// from r up to a growing height a H - r, as the study's drivers insert.
void pour(Mercury3D& d, ParticleSpecies* sp, unsigned n, double aStep, bool clampLow)
{
    const double s = std::cbrt(2.0);
    const double rMin = std::cbrt(0.5 / (s * s + 1.0) / (s + 1.0));
    SphericalParticle p;
    p.setSpecies(sp);
    p.setRadius(s * rMin);
    double a = 0.0;
    for (unsigned i = 0; i < n;) {
        const double r = p.getRadius();
        const double zTop = a * d.getZMax() - r;
        Vec3D x(d.random.getRandomNumber(d.getXMin() + r, d.getXMax() - r),
                d.random.getRandomNumber(d.getYMin() + r, d.getYMax() - r),
                d.random.getRandomNumber(d.getZMin() + r, clampLow ? std::max(d.getZMin() + r, zTop) : zTop));
        p.setPosition(x);
        if (d.checkParticleForInteraction(p)) {
            d.particleHandler.copyAndAddObject(p);
            p.setRadius(d.random.getRandomNumber(rMin, s * rMin));
            ++i;
        } else {
            a += aStep;
        }
    }
}

// A pour that ends when E_kin < E_el, tested every 101 steps from t = 20.
class Pour : public Mercury3D {
public:
    explicit Pour(const Settings& s) : s_(s) {}
    bool continueSolve() const override
    {
        if (getNumberOfTimeSteps() % 101 != 0 || getTime() < s_.minSettle) return true;
        if (getTime() >= s_.maxSettle) {
            settled = false;
            return false;
        }
        return getKineticEnergy() >= getElasticEnergy();
    }
    void printTime() const override
    {
        logger(INFO, "t=% E_kin/E_el=% particles=%", getTime(), getKineticEnergy() / getElasticEnergy(),
               particleHandler.getNumberOfObjects());
    }
    mutable bool settled = true;

protected:
    Settings s_;
};

class Walls : public Pour {
public:
    explicit Walls(const Settings& s) : Pour(s)
    {
        setName("walls");
        const double hw = s.width / 2;
        setDomain(Vec3D(-hw - s.wall, 0, -s.wall), Vec3D(hw + s.wall, s.length, s.height));
        setGravity(Vec3D(0, 0, -1));
        auto* sp = speciesHandler.copyAndAddObject(LinearViscoelasticFrictionSpecies());
        setMaterial(*sp, s);
        setTimeStep(0.1 * sp->getCollisionTime(1.0));
        setTimeMax(1e20);
        setSaveCount(1u << 30);
        quietFiles(*this);
        random.setRandomSeed(s.seed);
        PeriodicBoundary b;
        b.set(Vec3D(0, 1, 0), 0, s.length);
        boundaryHandler.copyAndAddObject(b);
        InfiniteWall w;
        w.setSpecies(sp);
        w.set(Vec3D(1, 0, 0), getMax());
        wallHandler.copyAndAddObject(w);
        w.set(Vec3D(-1, 0, 0), getMin());
        wallHandler.copyAndAddObject(w);
        w.set(Vec3D(0, 0, -1), getMin());
        wallHandler.copyAndAddObject(w);
        // insertion and the wall strips use the flow region
        setXMin(-hw);
        setXMax(hw);
        setZMin(0);
    }
    void setupInitialConditions() override
    {
        const unsigned n = static_cast<unsigned>(std::lround(s_.width * s_.length * 1.8 * s_.height));
        pour(*this, speciesHandler.getObject(0), n, 1e-5, true);
    }
    // Fixes every particle with (|x| > W/2 or z < 0) and z < H, deletes the rest.
    unsigned keepWalls()
    {
        for (BaseParticle* p : particleHandler) {
            const Vec3D& x = p->getPosition();
            if ((x.X > getXMax() || x.X < getXMin() || x.Z < getZMin()) && x.Z < getZMax()) p->fixParticle();
        }
        for (int i = static_cast<int>(particleHandler.getNumberOfObjects()) - 1; i >= 0; --i)
            if (!particleHandler.getObject(i)->isFixed()) particleHandler.removeObject(i);
        interactionHandler.clear();
        restartFile.open();
        writeRestartFile();
        restartFile.close();
        return particleHandler.getNumberOfObjects();
    }
};

class Fill : public Pour {
public:
    explicit Fill(const Settings& s) : Pour(s)
    {
        setName("walls");
        readRestartFile();
        setRestarted(false);
        setName("fill");
        quietFiles(*this);
        random.setRandomSeed(s.seed * 7919 + 1);
    }
    void setupInitialConditions() override
    {
        const unsigned n = static_cast<unsigned>(std::lround(s_.width * s_.length * s_.height));
        pour(*this, speciesHandler.getObject(0), n, 0.01 / n, false);
    }
    void save()
    {
        restartFile.open();
        writeRestartFile();
        restartFile.close();
    }
};

class Shear : public Mercury3D {
public:
    explicit Shear(const Settings& s) : s_(s)
    {
        setName("fill");
        readRestartFile();
        setRestarted(false);
        setName("shear");
        setTime(0);
        setTimeMax(s.tMax);
        setSaveCount(static_cast<unsigned>(std::lround(s.saveEvery / getTimeStep())));
        dataFile.setFileType(FileType::ONE_FILE);
        fStatFile.setFileType(FileType::ONE_FILE);
        eneFile.setFileType(FileType::ONE_FILE);
        restartFile.setFileType(FileType::ONE_FILE);
        statFile.setFileType(FileType::NO_FILE);
        setParticlesWriteVTK(false);
        setWallsWriteVTK(false);
    }
    void setupInitialConditions() override
    {
        for (BaseParticle* p : particleHandler)
            if (p->isFixed()) p->setVelocity(Vec3D(0, p->getPosition().X > 0 ? s_.velocity : -s_.velocity, 0));
    }
    void printTime() const override
    {
        logger(INFO, "t=% E_kin/E_el=%", getTime(), getKineticEnergy() / getElasticEnergy());
    }
    // Flow particles with their centre inside the rough wall layer.
    unsigned inWalls() const
    {
        unsigned n = 0;
        for (const BaseParticle* p : particleHandler) {
            const Vec3D& x = p->getPosition();
            if (!p->isFixed() && (x.Z < 0 || std::abs(x.X) > s_.width / 2)) ++n;
        }
        return n;
    }

private:
    Settings s_;
};

unsigned countFree(const ParticleHandler& h)
{
    unsigned n = 0;
    for (const BaseParticle* p : h) n += p->isFixed() ? 0 : 1;
    return n;
}

}  // namespace

int main(int argc, char* argv[])
{
    const Settings s = parse(argc, argv);
    std::string mk = "mkdir -p '" + s.out + "'";
    if (std::system(mk.c_str()) != 0) usage("cannot create " + s.out);
    // the files are named after the stage alone, in the run's directory, so
    // that MercuryCG finds them from there
    if (chdir(s.out.c_str()) != 0) usage("cannot enter " + s.out);
    std::ofstream log("cell.txt", std::ios::app);
    log.precision(17);
    if (s.stage == "all" || s.stage == "walls") {
        log << "settings mu_s " << s.muS << " mu_r " << s.muR << " mu_t " << s.muT << " width " << s.width
            << " length " << s.length << " height " << s.height << " seed " << s.seed << " velocity "
            << s.velocity << " t_max " << s.tMax << " save_every " << s.saveEvery << std::endl;
        Walls w(s);
        w.solve();
        const unsigned fixed = w.keepWalls();
        log << "walls end_time " << w.getTime() << " settled " << w.settled << " fixed " << fixed
            << " dt " << w.getTimeStep() << std::endl;
    }
    if (s.stage == "all" || s.stage == "fill") {
        Fill f(s);
        f.solve();
        f.save();
        log << "fill end_time " << f.getTime() << " settled " << f.settled << " particles "
            << f.particleHandler.getNumberOfObjects() << " free " << countFree(f.particleHandler) << std::endl;
    }
    if (s.stage == "all" || s.stage == "shear") {
        Shear sh(s);
        const auto t0 = std::chrono::steady_clock::now();
        sh.solve();
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        log << "shear end_time " << sh.getTime() << " free " << countFree(sh.particleHandler) << " in_walls "
            << sh.inWalls() << " wall_seconds " << secs << "\n";
    }
    return 0;
}
