<scene version="3.0.0">
	<!-- Mitsuba's principled BSDF: a plain one, one with every front lobe (metal, tinted specular, sheen, clear coat, specular 0.7), glass (spec_trans, anisotropic, coat, flatness), and a rough metal textured by a bitmap -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="45"/>
		<transform name="to_world">
			<lookat origin="0, 2.5, 6.5" target="0, 0.7, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.6" y="0.7" z="0"/>
		<float name="radius" value="0.7"/>
		<bsdf type="principled">
			<rgb name="base_color" value="0.8, 0.3, 0.2"/>
			<float name="roughness" value="0.4"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="0.7" z="-0.6"/>
		<float name="radius" value="0.7"/>
		<bsdf type="principled">
			<rgb name="base_color" value="0.2, 0.5, 0.9"/>
			<float name="roughness" value="0.3"/>
			<float name="metallic" value="0.4"/>
			<float name="spec_tint" value="0.6"/>
			<float name="sheen" value="0.7"/>
			<float name="sheen_tint" value="0.5"/>
			<float name="clearcoat" value="0.8"/>
			<float name="clearcoat_gloss" value="0.3"/>
			<float name="specular" value="0.7"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="1.6" y="0.7" z="0"/>
		<float name="radius" value="0.7"/>
		<bsdf type="principled">
			<rgb name="base_color" value="0.9, 0.8, 0.6"/>
			<float name="roughness" value="0.25"/>
			<float name="spec_trans" value="0.7"/>
			<float name="eta" value="1.45"/>
			<float name="anisotropic" value="0.5"/>
			<float name="clearcoat" value="0.5"/>
			<float name="clearcoat_gloss" value="0.9"/>
			<float name="flatness" value="0.4"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.5" y="0.4" z="1.4"/>
		<float name="radius" value="0.4"/>
		<bsdf type="principled">
			<texture type="bitmap" name="base_color">
				<string name="filename" value="texels.png"/>
				<string name="filter_type" value="nearest"/>
			</texture>
			<float name="roughness" value="0.5"/>
			<float name="metallic" value="0.9"/>
			<float name="anisotropic" value="0.8"/>
		</bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
