// Drives one robot in MobileSim through scripted experiments and logs every cycle, for
// checking mjxbot's motion limits and robot outlines against MobileSim's: top speed,
// acceleration and braking, the turn rate under HEAD (an action's setDeltaHeading) and
// under RVEL (a direct setRotVel), and where the robot stalls against a wall and a corner.
//
// usage: mobilesim_motion_probe -mjxbotLog FILE [-mjxbotRobot NAME] [ARIA options]
//        mobilesim_motion_probe -mjxbotWriteMap FILE
//   NAME: the robot model MobileSim was started with (its -r), for the log's header.
//   -mjxbotWriteMap writes the ARIA map the experiments assume (a 40 m x 40 m room with a
//   straight wall and a corner in it) and exits; MobileSim must be started on that map.
//
// Each experiment first stops the robot (direct setVel(0), setRotVel(0)) until the true
// pose stays put, places it at its start pose with SIM_SET_POSE, waits until three
// SIM_STAT packets report that pose, then runs its steps. A step holds one command for a
// number of cycles, or until ARIA has reported a stalled motor for STALL_CYCLES cycles in a
// row. A command goes one of three ways: "direct" (ArRobot::setVel / setRotVel, called
// every cycle), "action" (an ArAction whose fire() returns setVel and setDeltaHeading or
// setRotVel every cycle, as mjxbot's controllers do; ARIA turns a delta heading into an
// absolute HEAD command each cycle) or "raw" (ARIA's rotation commands switched off with
// stopStateReflection(), a DHEAD command packet sent every cycle, and setVel). ARIA never
// sends DHEAD itself, but MobileSim caps a DHEAD as it caps a HEAD, without the heading
// error that limits a HEAD: only a DHEAD shows the cap of models that turn faster than a
// HEAD ever asks for.
//
// The script runs as a sensor-interpretation task (after this cycle's SIP, before the
// action resolver and the state reflector), so the command a cycle line shows is the one
// ARIA sent in that cycle; its effect shows from the next line on. The line itself is
// written by a user task, after the state reflector. The log's format: FORMAT.md beside
// the readings.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <Aria.h>

#include "mjxbot_sim.h"

namespace {

const int STALL_CYCLES = 5;  // stalled cycles in a row that end a "until stall" step
const int UNTIL_STALL = 0;  // a step's cycles: run until the stall (or MAX_STALL_CYCLES)
const int MAX_STALL_CYCLES = 1500;
const int STOP_CYCLES = 3;  // unchanged true poses that count as stopped
const int SETTLE_CYCLES = 3;  // SIM_STAT packets at the start pose before the first step
const int MAX_PLACE_CYCLES = 100;
const int FOOTPRINT_GAP_MM = 800;  // start: robot centre to the wall

// The room of the experiments (mm): the square, a straight wall with the robot on its
// -x side, and a corner of two walls with the robot in its -x, -y quadrant.
const int ROOM_HALF_MM = 20000;
const int WALL_X_MM = 15000;
const int WALL_Y0_MM = 0;
const int WALL_Y1_MM = 19000;
const int CORNER_X_MM = -10000;
const int CORNER_Y_MM = 15000;
const int CORNER_ARM_MM = 6000;

enum Path { DIRECT, ACTION, RAW };
const char *const PATH_NAMES[] = {"direct", "action", "raw"};
const char *const PATH_CODES[] = {"D", "A", "R"};
enum Rot { DELTA_HEADING, ROT_VEL };

struct Step {
    Path path;
    int vel;  // mm/s
    Rot rot;
    int rot_value;  // deg (delta heading) or deg/s (rotational velocity)
    int cycles;  // or UNTIL_STALL
};

struct Experiment {
    std::string name;
    int x, y, th;  // start pose, mm and deg, map frame
    std::string walls;  // "x1 y1 x2 y2" of each wall it is about, ";" between walls
    std::vector<Step> steps;
};

Step direct(int vel, int rotVel, int cycles) {
    Step s = {DIRECT, vel, ROT_VEL, rotVel, cycles};
    return s;
}

Step actionHeading(int vel, int deltaHeading, int cycles) {
    Step s = {ACTION, vel, DELTA_HEADING, deltaHeading, cycles};
    return s;
}

Step rawDeltaHeading(int vel, int deltaHeading, int cycles) {
    Step s = {RAW, vel, DELTA_HEADING, deltaHeading, cycles};
    return s;
}

std::string wallText(int x1, int y1, int x2, int y2) {
    char text[64];
    snprintf(text, sizeof text, "%d %d %d %d", x1, y1, x2, y2);
    return text;
}

std::string straightWall() { return wallText(WALL_X_MM, WALL_Y0_MM, WALL_X_MM, WALL_Y1_MM); }

std::string cornerWalls() {
    return wallText(CORNER_X_MM - CORNER_ARM_MM, CORNER_Y_MM, CORNER_X_MM, CORNER_Y_MM) + ";" +
           wallText(CORNER_X_MM, CORNER_Y_MM, CORNER_X_MM, CORNER_Y_MM - CORNER_ARM_MM);
}

Experiment experiment(const std::string &name, int x, int y, int th, const std::string &walls,
                      const std::vector<Step> &steps) {
    Experiment e;
    e.name = name;
    e.x = x;
    e.y = y;
    e.th = th;
    e.walls = walls;
    e.steps = steps;
    return e;
}

std::vector<Experiment> script() {
    std::vector<Experiment> all;
    const int laneX = -ROOM_HALF_MM + 2000;
    // a. top speed (setVel far above every model's limits; ARIA clamps it to its
    //    TransVelMax), then braking; a2 the same, long enough for 2 m/s at 300 mm/s^2.
    all.push_back(experiment("speed-5000", laneX, -15000, 0, "",
                             {direct(5000, 0, 60), direct(0, 0, 40)}));
    all.push_back(experiment("speed-5000-long", laneX, -10000, 0, "",
                             {direct(5000, 0, 120), direct(0, 0, 90)}));
    // b. the seed controller's speed.
    all.push_back(experiment("step-500", laneX, -5000, 0, "",
                             {direct(500, 0, 40), direct(0, 0, 30)}));
    // c. turning in place: HEAD by an action's setDeltaHeading each cycle, then RVEL.
    all.push_back(experiment("turn-dhead+170", 0, -15000, 0, "",
                             {actionHeading(0, 170, 40), actionHeading(0, 0, 30)}));
    all.push_back(experiment("turn-dhead-170", 0, -15000, 0, "",
                             {actionHeading(0, -170, 40), actionHeading(0, 0, 30)}));
    all.push_back(experiment("turn-rvel+1000", 0, -15000, 0, "",
                             {direct(0, 1000, 40), direct(0, 0, 20)}));
    all.push_back(experiment("turn-rvel-1000", 0, -15000, 0, "",
                             {direct(0, -1000, 40), direct(0, 0, 20)}));
    //    The HEAD cap itself (MobileSim's SETRV default_speed), by raw DHEAD packets.
    all.push_back(experiment("turn-raw-dhead+1000", 0, -15000, 0, "",
                             {rawDeltaHeading(0, 1000, 40), direct(0, 0, 20)}));
    all.push_back(experiment("turn-raw-dhead-1000", 0, -15000, 0, "",
                             {rawDeltaHeading(0, -1000, 40), direct(0, 0, 20)}));
    // d. footprint: the straight wall, heading h between the driving axis and the wall's
    //    normal, forward (the front towards the wall) and backward (the rear towards it).
    const int headings[] = {0, 15, 30, 45, 60, 75};
    for (int h : headings) {
        char name[64];
        snprintf(name, sizeof name, "wall-h%02d-forward", h);
        all.push_back(experiment(name, WALL_X_MM - FOOTPRINT_GAP_MM, 4000, h, straightWall(),
                                 {direct(50, 0, UNTIL_STALL)}));
        snprintf(name, sizeof name, "wall-h%02d-backward", h);
        all.push_back(experiment(name, WALL_X_MM - FOOTPRINT_GAP_MM, 4000, h + 180,
                                 straightWall(), {direct(-50, 0, UNTIL_STALL)}));
    }
    // The same wall from its +x side (heading 0 only): a map line is drawn into the
    // 20 mm cells on one side of it.
    all.push_back(experiment("wall-far-side-h00-forward", WALL_X_MM + FOOTPRINT_GAP_MM, 4000,
                             180, straightWall(), {direct(50, 0, UNTIL_STALL)}));
    all.push_back(experiment("wall-far-side-h00-backward", WALL_X_MM + FOOTPRINT_GAP_MM, 4000,
                             0, straightWall(), {direct(-50, 0, UNTIL_STALL)}));
    // The corner, approached along its bisector.
    all.push_back(experiment("corner-forward", CORNER_X_MM - FOOTPRINT_GAP_MM,
                             CORNER_Y_MM - FOOTPRINT_GAP_MM, 45, cornerWalls(),
                             {direct(50, 0, UNTIL_STALL)}));
    all.push_back(experiment("corner-backward", CORNER_X_MM - FOOTPRINT_GAP_MM,
                             CORNER_Y_MM - FOOTPRINT_GAP_MM, 225, cornerWalls(),
                             {direct(-50, 0, UNTIL_STALL)}));
    return all;
}

bool writeMap(const char *path) {
    const int h = ROOM_HALF_MM;
    const int c = CORNER_ARM_MM;
    const int lines[][4] = {
        {-h, -h, h, -h}, {h, -h, h, h}, {h, h, -h, h}, {-h, h, -h, -h},
        {WALL_X_MM, WALL_Y0_MM, WALL_X_MM, WALL_Y1_MM},
        {CORNER_X_MM - c, CORNER_Y_MM, CORNER_X_MM, CORNER_Y_MM},
        {CORNER_X_MM, CORNER_Y_MM, CORNER_X_MM, CORNER_Y_MM - c}};
    const int count = sizeof lines / sizeof lines[0];
    FILE *out = fopen(path, "w");
    if (out == NULL) {
        return false;
    }
    const Experiment first = script()[0];
    fprintf(out, "2D-Map\nLineMinPos: %d %d\nLineMaxPos: %d %d\nNumLines: %d\n", -h, -h, h, h,
            count);
    fprintf(out, "Cairn: RobotHome %d %d %d \"\" ICON \"start0\"\nLINES\n", first.x, first.y,
            first.th);
    for (int i = 0; i < count; i++) {
        fprintf(out, "%d %d %d %d\n", lines[i][0], lines[i][1], lines[i][2], lines[i][3]);
    }
    fprintf(out, "DATA\n");
    return fclose(out) == 0;
}

// What the action returns while the script's command goes the action's way.
class ScriptAction : public ArAction {
public:
    ScriptAction() : ArAction("mjxbotMotionScript"), myActive(false), myStep() {}

    void command(bool active, const Step &step) {
        myActive = active;
        myStep = step;
    }

    virtual ArActionDesired *fire(ArActionDesired) {
        myDesired.reset();
        if (!myActive) {
            return NULL;
        }
        myDesired.setVel(myStep.vel);
        if (myStep.rot == DELTA_HEADING) {
            myDesired.setDeltaHeading(myStep.rot_value);
        } else {
            myDesired.setRotVel(myStep.rot_value);
        }
        return &myDesired;
    }

private:
    bool myActive;
    Step myStep;
    ArActionDesired myDesired;
};

enum Phase { STOP, PLACE, RUN, DONE };
const char *const PHASE_NAMES[] = {"stop", "place", "run", "done"};

class Script {
public:
    Script(ArRobot *robot, mjxbot::SimStat *sim, ScriptAction *action, FILE *out)
        : myRobot(robot), mySim(sim), myAction(action), myOut(out), myExperiments(script()),
          myIndex(0), myPhase(STOP), myStepIndex(0), myStepCycle(0), myPhaseCycles(0),
          myStill(0), myStalled(0), myFailures(0), myCount(0), myLastX(0), myLastY(0),
          myLastTh(0), myScriptTask(this, &Script::decide), myLogTask(this, &Script::log) {
        myCommand = direct(0, 0, 0);
    }

    ArFunctor *scriptTask() { return &myScriptTask; }
    ArFunctor *logTask() { return &myLogTask; }
    int failures() const { return myFailures; }
    bool done() const { return myPhase == DONE; }

    void header(const char *robotName) {
        fprintf(myOut, "# mjxbot-mobilesim-motion-probe 1\n");
        fprintf(myOut, "# robot: %s\n", robotName != NULL ? robotName
                                                          : myRobot->getRobotSubType());
        fprintf(myOut, "# aria: type %s subtype %s TransVelMax %.0f RotVelMax %.0f "
                       "TransAccel %.0f TransDecel %.0f RotAccel %.0f RotDecel %.0f\n",
                myRobot->getRobotType(), myRobot->getRobotSubType(),
                myRobot->getTransVelMax(), myRobot->getRotVelMax(), myRobot->getTransAccel(),
                myRobot->getTransDecel(), myRobot->getRotAccel(), myRobot->getRotDecel());
        fprintf(myOut, "# stall: %d cycles in a row end an until-stall step (at most %d "
                       "cycles)\n", STALL_CYCLES, MAX_STALL_CYCLES);
        for (size_t i = 0; i < myExperiments.size(); i++) {
            const Experiment &e = myExperiments[i];
            fprintf(myOut, "# experiment %d %s: start %d %d %d", static_cast<int>(i),
                    e.name.c_str(), e.x, e.y, e.th);
            fprintf(myOut, "; walls %s;", e.walls.empty() ? "none" : e.walls.c_str());
            for (const Step &s : e.steps) {
                fprintf(myOut, " %s vel %d %s %d for %s", PATH_NAMES[s.path],
                        s.vel, s.rot == DELTA_HEADING ? "dh" : "rv", s.rot_value,
                        s.cycles == UNTIL_STALL ? "stall" : std::to_string(s.cycles).c_str());
                fprintf(myOut, "%s", &s == &e.steps.back() ? "\n" : ",");
            }
        }
        fprintf(myOut, "# columns: cycle t_ms exp phase step odom_x odom_y odom_th true_x "
                       "true_y true_th sim_stats vel rot_vel stall_left stall_right path "
                       "cmd_vel rot cmd_rot\n");
        fflush(myOut);
    }

    void end() {
        fprintf(myOut, "# end: %ld cycles, %d experiment(s) failed\n", myCount, myFailures);
        fflush(myOut);
    }

private:
    void send(const Step &step) {
        myCommand = step;
        if (step.path == ACTION) {
            myAction->command(true, step);
            myRobot->clearDirectMotion();
            return;
        }
        myAction->command(false, step);
        if (step.path == RAW) {
            myRobot->stopStateReflection();
            myRobot->setVel(step.vel);  // translation only: rotation stays unreflected
            myRobot->comInt(ArCommands::DHEAD, static_cast<short>(step.rot_value));
            return;
        }
        myRobot->setVel(step.vel);
        myRobot->setRotVel(step.rot_value);
    }

    bool stalled() const {
        return myRobot->isLeftMotorStalled() || myRobot->isRightMotorStalled();
    }

    void enter(Phase phase) {
        myPhase = phase;
        myPhaseCycles = 0;
        myStill = 0;
    }

    // This cycle's command, from the SIP and SIM_STAT just received.
    void decide() {
        if (myPhase == DONE) {
            return;
        }
        const Experiment &e = myExperiments[myIndex];
        myPhaseCycles++;
        bool moved = mySim->x != myLastX || mySim->y != myLastY || mySim->th != myLastTh;
        myLastX = mySim->x;
        myLastY = mySim->y;
        myLastTh = mySim->th;
        if (myPhase == STOP) {
            send(direct(0, 0, 0));
            myStill = moved || fabs(myRobot->getVel()) > 0.5 || fabs(myRobot->getRotVel()) > 0.5
                          ? 0 : myStill + 1;
            if (myStill >= STOP_CYCLES || myPhaseCycles > MAX_PLACE_CYCLES) {
                mySim->setTruePose(e.x, e.y, e.th);
                enter(PLACE);
            }
            return;
        }
        if (myPhase == PLACE) {
            send(direct(0, 0, 0));
            bool there = mySim->count > 0 && abs(mySim->x - e.x) <= 1 &&
                         abs(mySim->y - e.y) <= 1 &&
                         ((mySim->th - e.th) % 360 + 360) % 360 == 0;
            myStill = there ? myStill + 1 : 0;
            if (myStill >= SETTLE_CYCLES) {
                enter(RUN);
                myStepIndex = 0;
                myStepCycle = 0;
                myStalled = 0;
            } else if (myPhaseCycles > MAX_PLACE_CYCLES) {
                fprintf(myOut, "# result %d %s: failed, the start pose was not reached\n",
                        myIndex, e.name.c_str());
                myFailures++;
                next();
                return;
            } else {
                if (myPhaseCycles % 20 == 0) {
                    mySim->setTruePose(e.x, e.y, e.th);  // once more, in case it was lost
                }
                return;
            }
        }
        // RUN
        const Step &step = e.steps[myStepIndex];
        bool over;
        if (step.cycles == UNTIL_STALL) {
            myStalled = myStepCycle > 0 && stalled() ? myStalled + 1 : 0;
            over = myStalled >= STALL_CYCLES || myStepCycle >= MAX_STALL_CYCLES;
            if (over) {
                result(e, myStalled >= STALL_CYCLES);
            }
        } else {
            over = myStepCycle >= step.cycles;
        }
        if (over) {
            myStepIndex++;
            myStepCycle = 0;
            myStalled = 0;
            if (myStepIndex >= static_cast<int>(e.steps.size())) {
                if (e.steps.back().cycles != UNTIL_STALL) {
                    result(e, false);
                }
                next();
                return;
            }
        }
        send(e.steps[myStepIndex]);
        myStepCycle++;
    }

    void result(const Experiment &e, bool stalledThere) {
        fprintf(myOut, "# result %d %s: %s true %d %d %d odom %.1f %.1f %.2f; walls %s\n",
                myIndex, e.name.c_str(),
                e.steps.back().cycles != UNTIL_STALL ? "done"
                                                     : stalledThere ? "stalled" : "no stall",
                mySim->x, mySim->y, mySim->th, myRobot->getX(), myRobot->getY(),
                myRobot->getTh(), e.walls.empty() ? "none" : e.walls.c_str());
        if (e.steps.back().cycles == UNTIL_STALL && !stalledThere) {
            myFailures++;
        }
    }

    void next() {
        myIndex++;
        if (myIndex >= static_cast<int>(myExperiments.size())) {
            send(direct(0, 0, 0));
            myPhase = DONE;
            return;
        }
        send(direct(0, 0, 0));
        enter(STOP);
    }

    void log() {
        if (myCount == 0) {
            myStart.setToNow();
        }
        const Step &c = myCommand;
        fprintf(myOut, "%ld %lld %d %s %d %.1f %.1f %.2f %d %d %d %ld %.1f %.1f %d %d %s %d %s "
                       "%d\n",
                myCount, static_cast<long long>(myStart.mSecSince()),
                myPhase == DONE ? static_cast<int>(myExperiments.size()) : myIndex,
                PHASE_NAMES[myPhase], myPhase == RUN ? myStepIndex : -1, myRobot->getX(),
                myRobot->getY(), myRobot->getTh(), mySim->x, mySim->y, mySim->th, mySim->count,
                myRobot->getVel(), myRobot->getRotVel(), myRobot->isLeftMotorStalled() ? 1 : 0,
                myRobot->isRightMotorStalled() ? 1 : 0, PATH_CODES[c.path], c.vel,
                c.rot == DELTA_HEADING ? "dh" : "rv", c.rot_value);
        myCount++;
        if (myCount % 10 == 0) {
            fflush(myOut);
        }
        if (myPhase == DONE) {
            myRobot->stopRunning();
        }
    }

    ArRobot *myRobot;
    mjxbot::SimStat *mySim;
    ScriptAction *myAction;
    FILE *myOut;
    std::vector<Experiment> myExperiments;
    int myIndex;
    Phase myPhase;
    int myStepIndex;
    int myStepCycle;
    int myPhaseCycles;
    int myStill;
    int myStalled;
    int myFailures;
    long myCount;
    int myLastX, myLastY, myLastTh;
    Step myCommand;
    ArTime myStart;
    ArFunctorC<Script> myScriptTask;
    ArFunctorC<Script> myLogTask;
};

void usage(const char *why) {
    fprintf(stderr, "mobilesim_motion_probe: %s\nusage: mobilesim_motion_probe -mjxbotLog FILE "
                    "[-mjxbotRobot NAME] [ARIA options]\n       mobilesim_motion_probe "
                    "-mjxbotWriteMap FILE\n", why);
    exit(2);
}

}  // namespace

int main(int argc, char **argv) {
    const char *logPath = NULL;
    const char *robotName = NULL;
    const char *mapPath = NULL;
    std::vector<char *> ariaArgs(1, argv[0]);
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "-mjxbotLog") == 0 && i + 1 < argc) {
            logPath = argv[++i];
        } else if (strcmp(arg, "-mjxbotRobot") == 0 && i + 1 < argc) {
            robotName = argv[++i];
        } else if (strcmp(arg, "-mjxbotWriteMap") == 0 && i + 1 < argc) {
            mapPath = argv[++i];
        } else if (strncmp(arg, "-mjxbot", 7) == 0) {
            usage("unknown option or missing value");
        } else {
            ariaArgs.push_back(argv[i]);
        }
    }
    if (mapPath != NULL) {
        if (!writeMap(mapPath)) {
            usage("cannot write the map");
        }
        return 0;
    }
    if (logPath == NULL) {
        usage("-mjxbotLog is required");
    }
    FILE *out = fopen(logPath, "w");
    if (out == NULL) {
        usage("cannot open the log file");
    }

    Aria::init();
    int ariaArgc = static_cast<int>(ariaArgs.size());
    ariaArgs.push_back(NULL);
    ArArgumentParser parser(&ariaArgc, ariaArgs.data());
    parser.loadDefaultArguments();
    ArRobot robot;
    ArRobotConnector connector(&parser, &robot);
    if (!connector.connectRobot()) {
        fprintf(stderr, "mobilesim_motion_probe: could not connect to the robot\n");
        Aria::exit(3);
    }
    if (!Aria::parseArgs() || !parser.checkHelpAndWarnUnparsed()) {
        Aria::exit(2);
    }

    mjxbot::SimStat sim(&robot);
    ScriptAction action;
    Script run(&robot, &sim, &action, out);
    robot.lock();
    run.header(robotName);
    sim.requestEveryCycle();
    robot.addAction(&action, 50);
    robot.addSensorInterpTask("mjxbotMotionScript", 20, run.scriptTask());
    robot.addUserTask("mjxbotMotionLog", 20, run.logTask());
    robot.enableMotors();
    robot.unlock();
    robot.run(true);  // returns after the last experiment, or when the connection is lost
    run.end();
    fclose(out);
    Aria::exit(run.done() && run.failures() == 0 ? 0 : 4);
    return 0;
}
