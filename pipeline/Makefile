# Drives froth's stages per scene with real file dependencies: a stage's
# stamp depends on the scene file, the command-line settings and the stage
# before, so touching a scene redoes only what depends on it (and froth
# itself skips frames whose files already match the scene's settings). The
# froth binary is built first but is not a dependency: a rebuilt froth
# redoes nothing by itself (delete the stamps, or pass --force to froth).
#
#   make -C pipeline dambreak                    # every stage of one scene
#   make -C pipeline dambreak VARIANT=preview    # a variant of the scene
#   make -C pipeline dambreak SET="solver.spacing=0.01 scene.frames=10"
#   make -C pipeline dambreak THREADS=2 FRAMES=1-12
#   make -C pipeline beer_ale VARIANT=demo RENDER_FRAMES=15-15   # render one frame
#   make -C pipeline dambreak-preview            # simulate, then the flipbook only

FROTH ?= ../target/dist/froth
OUT ?= ../out
# Scenes with bubbles also run `froth instance`; scenes of several liquids
# also run `froth volume`.
BUBBLE_SCENES := bubble_tank beer_ale beer_stout
VOLUME_SCENES := ink immiscible three_fluids oil_spill
SCENES := dambreak $(VOLUME_SCENES) $(BUBBLE_SCENES)
# RES=preview is the same as VARIANT=preview.
RES ?=
VARIANT ?= $(RES)
SET ?=
THREADS ?=
FRAMES ?=

ARGS := $(if $(VARIANT),--variant $(VARIANT)) $(foreach s,$(SET),--set $(s))
RUN := $(if $(THREADS),--threads $(THREADS)) $(if $(FRAMES),--frames $(FRAMES))
# Frames rendered and composited (default: FRAMES): renders are the slow part.
RENDER_FRAMES ?= $(FRAMES)
RENDER_RUN := $(if $(THREADS),--threads $(THREADS)) $(if $(RENDER_FRAMES),--frames $(RENDER_FRAMES))
.PHONY: all preview $(SCENES) $(SCENES:%=%-preview) $(FROTH) FORCE
# Stamps and settings files are kept, not treated as intermediate.
.SECONDARY:
all: $(SCENES)

$(FROTH):
	cd .. && cargo build --profile dist

# The command-line settings, rewritten only when they change, so a new
# VARIANT or SET redoes the stages like an edited scene file does.
$(OUT)/%/settings: FORCE
	@mkdir -p $(@D)
	@echo '$(ARGS)' | cmp -s - $@ || echo '$(ARGS)' > $@

# simulate: <out>/<scene>/particles/fluid.<f>.ply, state/state.<f>.bin and,
# with bubbles, bubbles/bubbles.<f>.ply
$(OUT)/%/simulate.stamp: %/scene.toml $(OUT)/%/settings | $(FROTH)
	$(FROTH) check $< $(ARGS) > $(OUT)/$*/check.txt || { cat $(OUT)/$*/check.txt; exit 1; }
	$(FROTH) simulate $< $(ARGS) $(RUN) --out $(OUT)/$* --restart-stale
	touch $@

# surface: <out>/<scene>/surface/<mesh>.<f>.obj and .ply
$(OUT)/%/surface.stamp: $(OUT)/%/simulate.stamp
	$(FROTH) surface $*/scene.toml $(ARGS) $(RUN) --out $(OUT)/$*
	touch $@

# instance: <out>/<scene>/instance/bubbles.<f>.inc (scenes with bubbles)
$(OUT)/%/instance.stamp: $(OUT)/%/simulate.stamp
	$(FROTH) instance $*/scene.toml $(ARGS) $(RUN) --out $(OUT)/$*
	touch $@

# volume: <out>/<scene>/volume/<scene>.<f>.vdb (scenes of several liquids)
$(OUT)/%/volume.stamp: $(OUT)/%/simulate.stamp
	$(FROTH) volume $*/scene.toml $(ARGS) $(RUN) --out $(OUT)/$*
	touch $@

# preview: <out>/<scene>/preview/preview.<f>.png, preview.gif and, with
# ffmpeg, preview.mp4: the particle cache drawn without a renderer.
$(OUT)/%/preview.stamp: $(OUT)/%/simulate.stamp
	$(FROTH) preview $*/scene.toml $(ARGS) $(RUN) --out $(OUT)/$*
	touch $@

# scene: <out>/<scene>/povray/<scene>.<f>.pov, .ini, the includes and
# <scene>.mk, the rules that render each frame's layers; it needs the
# surfaces (and the bubble includes).
$(OUT)/%/scene.stamp: $(OUT)/%/surface.stamp
	$(FROTH) scene $*/scene.toml $(ARGS) $(RENDER_RUN) --out $(OUT)/$*
	touch $@
$(foreach s,$(BUBBLE_SCENES),$(OUT)/$(s)/scene.stamp): $(OUT)/%/scene.stamp: $(OUT)/%/instance.stamp
# A dye's media (froth volume) goes into the liquid's interior.
$(foreach s,$(VOLUME_SCENES),$(OUT)/$(s)/scene.stamp): $(OUT)/%/scene.stamp: $(OUT)/%/volume.stamp

# render: every frame's layers with POV-Ray (<out>/<scene>/render/<layer>/),
# through froth's make rules, so `-j N` renders N pictures at once.
$(OUT)/%/render.stamp: $(OUT)/%/scene.stamp
	$(MAKE) -C $(OUT)/$* -f povray/$*.mk all
	touch $@

# composite: <out>/<scene>/composite/<scene>.<f>.png and .sheet.png
$(OUT)/%/composite.stamp: $(OUT)/%/render.stamp
	$(FROTH) composite $*/scene.toml $(ARGS) $(RENDER_RUN) --out $(OUT)/$*
	touch $@

$(BUBBLE_SCENES): %: $(OUT)/%/instance.stamp
$(VOLUME_SCENES): %: $(OUT)/%/volume.stamp
$(SCENES): %: $(OUT)/%/composite.stamp

# <scene>-preview: simulate and preview one scene; preview: every scene.
$(SCENES:%=%-preview): %-preview: $(OUT)/%/preview.stamp
	@echo "$*: pictures of the cache in $(OUT)/$*/preview/"
preview: $(SCENES:%=%-preview)

$(SCENES): %: $(OUT)/%/surface.stamp
	@echo "$@: cache in $(OUT)/$@ (particles/, state/, surface/$(if $(filter $@,$(BUBBLE_SCENES)), bubbles/ instance/)$(if $(filter $@,$(VOLUME_SCENES)), volume/), povray/, render/); pictures in $(OUT)/$@/composite/; resolved settings in $(OUT)/$@/check.txt"

# The pictures of README.md and docs/: a telling late frame of each of the
# seven seed scenes at 1280x720 with antialiasing, from their preview (the
# beers from their first 0.6 s, the `demo` variant), copied with its contact
# sheet to docs/pictures/<scene>.png and <scene>.sheet.png
# (docs/rendering.md#pictures).
PICTURES := ink:preview:20 immiscible:preview:20 three_fluids:preview:20 oil_spill:preview:20 bubble_tank:preview:26 beer_ale:demo:15 beer_stout:demo:15
PICTURE_SET := render.width=1280 render.height=720 render.antialias=0.3
.PHONY: pictures
pictures:
	@mkdir -p ../docs/pictures
	@set -e; for p in $(PICTURES); do \
		s=$${p%%:*}; rest=$${p#*:}; v=$${rest%%:*}; f=$${rest#*:}; \
		start=$$(date +%s); \
		$(MAKE) $$s VARIANT=$$v SET="$(PICTURE_SET)" RENDER_FRAMES=$$f-$$f; \
		cp $(OUT)/$$s/composite/$$s.$$(printf %04d $$f).png ../docs/pictures/$$s.png; \
		cp $(OUT)/$$s/composite/$$s.$$(printf %04d $$f).sheet.png ../docs/pictures/$$s.sheet.png; \
		echo "pictures: $$s frame $$f in $$(( $$(date +%s) - start )) s"; \
	done
