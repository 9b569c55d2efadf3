<scene version="3.0.0">
	<!-- tinted specular reflection and transmission (specular_reflectance, specular_transmittance) of smooth and rough glass, a pane and plastics; a bitmap read raw as colour, and one decoded from sRGB as a blend's weight -->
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
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="texels.png"/>
				<boolean name="raw" value="true"/>
				<transform name="to_uv"><scale x="3" y="3"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.6" y="0.7" z="0"/>
		<float name="radius" value="0.7"/>
		<bsdf type="dielectric">
			<float name="int_ior" value="1.5"/>
			<rgb name="specular_reflectance" value="0.3, 0.7, 1.0"/>
			<rgb name="specular_transmittance" value="1.0, 0.7, 0.4"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="0.7" z="-0.6"/>
		<float name="radius" value="0.7"/>
		<bsdf type="roughdielectric">
			<float name="alpha" value="0.2"/>
			<rgb name="specular_reflectance" value="1.0, 0.4, 0.4"/>
			<rgb name="specular_transmittance" value="0.5, 0.9, 0.6"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="1.6" y="0.7" z="0"/>
		<float name="radius" value="0.7"/>
		<bsdf type="plastic">
			<rgb name="diffuse_reflectance" value="0.2, 0.3, 0.6"/>
			<rgb name="specular_reflectance" value="1.0, 0.6, 0.2"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.8" y="0.35" z="1.3"/>
		<float name="radius" value="0.35"/>
		<bsdf type="roughplastic">
			<float name="alpha" value="0.15"/>
			<rgb name="diffuse_reflectance" value="0.6, 0.6, 0.6"/>
			<rgb name="specular_reflectance" value="0.2, 0.5, 1.0"/>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale x="0.6" y="0.5"/><rotate y="1" angle="30"/><translate x="-0.7" y="0.5" z="1.4"/></transform>
		<bsdf type="thindielectric">
			<rgb name="specular_reflectance" value="0.2, 1.0, 0.3"/>
			<rgb name="specular_transmittance" value="0.9, 0.8, 0.5"/>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale x="1.2" y="0.8"/><translate y="1.2" z="-2.2"/></transform>
		<bsdf type="twosided">
			<bsdf type="blendbsdf">
				<texture type="bitmap" name="weight">
					<string name="filename" value="heights.png"/>
				</texture>
				<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf>
				<bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.9, 0.9"/></bsdf>
			</bsdf>
		</bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
